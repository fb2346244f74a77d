# The report's own sampling ("projection raycast orientation"): probes start
# on a grid over the far plane and travel along +z_eye back towards the camera,
# so every object in the view volume is found whatever O is. Where a probe
# hits (the back of an object), a second ray from the camera through that
# point finds the visible point, which is joined to its place on the screen.
#
# Look at: the dashed probes, parallel for every O; the solid projection rays,
# converging at O = 0 and parallel at O = 1; at O = 0 the probes are spread
# over the whole (large) far plane, so only a few of them meet the objects.
name: far-plane
image: {width: 960, height: 540}
scene:
  background: [0.05, 0.05, 0.07]
  objects:
    - {shape: sphere, radius: 1.0, center: [0, 0.8, 0], color: [0.9, 0.5, 0.3]}
    - {shape: box, size: 1.2, center: [-1.8, 0.6, -2.5], rotate: [0, 25, 0], color: [0.3, 0.55, 0.9]}
    - {shape: torus, radii: [0.8, 0.25], center: [1.8, 0.8, -1.5], rotate: [70, 0, 0], color: [0.8, 0.7, 0.25]}
    - {shape: plane, size: [14, 20], center: [0, -0.2, -3], color: [0.42, 0.44, 0.46]}
cameras:
  primary: {eye: [0, 1.5, 7], target: [0, 0.6, 0], fov_y: 40, near: 1.5, far: 14}
  observer: {eye: [13, 6, 5], target: [0, 0.6, 0], fov_y: 50, near: 0.5, far: 100}
sweep:
  frames: 60
  vary:
    cameras.primary.O: {from: 0.0, to: 1.0, ease: smoothstep}
panels: [primary, observer]
overlay:
  view_volume: {faces: false}
  rays: {sampling: far-plane, grid: [16, 9], probes: true}
