# Where depth precision goes: z_n against eye depth, and the smallest depth
# step a 24-bit buffer can tell apart, as the camera goes from perspective to
# orthographic.
#
# Look at: at O = 0 the curve rises steeply near the near plane and flattens
# far away, so the far half of the scene shares a sliver of z_n and the
# smallest distinguishable step grows with the square of the distance (the
# log axis on the right); a near plane 10x closer makes it 10x worse (sweep
# cameras.primary.near to see it). At O = 1 z_n is linear in depth and the
# step is the same everywhere. Change depth_panel.format to float32-reversed
# to see why reversed-Z float buffers fix perspective depth ([0, 1] depth with
# clip control), and to float32-reversed-gl to see that in OpenGL's [-1, 1]
# convention without clip control they do not (z_n is rounded first).
name: depth-precision
image: {width: 640, height: 360}
scene:
  background: [0.05, 0.05, 0.07]
  objects:
    - {shape: plane, size: [10, 90], center: [0, -0.5, -40], color: [0.42, 0.44, 0.46]}
    - {shape: box, size: 1.0, center: [-1.5, 0.0, -2], color: [0.3, 0.55, 0.9]}
    - {shape: box, size: 1.0, center: [1.5, 0.0, -10], color: [0.4, 0.8, 0.45]}
    - {shape: box, size: 1.0, center: [-1.5, 0.0, -30], color: [0.85, 0.3, 0.35]}
    - {shape: box, size: 1.0, center: [1.5, 0.0, -70], color: [0.8, 0.7, 0.25]}
cameras:
  primary: {eye: [0, 1.0, 5], target: [0, 0.5, 0], fov_y: 40, near: 0.5, far: 100}
sweep:
  frames: 48
  vary:
    cameras.primary.O: {from: 0.0, to: 1.0, ease: smoothstep}
panels: [primary, depth]
depth_panel: {format: unorm24}
overlay: {rays: {grid: [8, 5], color_by: ndc-depth}}
