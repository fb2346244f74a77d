# The main job: the perspective-to-orthographic transition, O from 0 to 1.
#
# A sphere sits on the focus plane (the camera's target): with the default
# near_scale "focus" it keeps its size in every frame while the two rows of
# columns, receding from the camera, straighten from converging lines
# (perspective) into parallel ones (orthographic), and the far cubes grow
# to the size of the near ones.
name: transition
output: {aovs: [depth], animation: [mp4, gif], fps: 24}   # -> outputs/transition
figure: {O: [0, 0.25, 0.5, 0.75, 1], caption: "O = {O:.2f}", width: 13.33in, dpi: 150}   # a 2000x1125 slide
workers: 2                       # two processes: 1.7x the frames/s of two threads here (bench_batch)
image: {width: 960, height: 540, samples: 1}
scene:
  background: [0.06, 0.07, 0.09]
  objects:
    - {shape: plane, size: [30, 60], center: [0, 0, -10], color: [0.42, 0.44, 0.46]}
    - {shape: sphere, radius: 0.8, center: [0, 0.8, 0], color: [0.9, 0.5, 0.3]}
    # a receding row of columns on each side
    - {shape: cylinder, radius: 0.25, height: 2.4, center: [-2.2, 1.2, 3], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.25, height: 2.4, center: [-2.2, 1.2, 0], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.25, height: 2.4, center: [-2.2, 1.2, -3], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.25, height: 2.4, center: [-2.2, 1.2, -6], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.25, height: 2.4, center: [-2.2, 1.2, -9], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.25, height: 2.4, center: [-2.2, 1.2, -12], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.25, height: 2.4, center: [2.2, 1.2, 3], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.25, height: 2.4, center: [2.2, 1.2, 0], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.25, height: 2.4, center: [2.2, 1.2, -3], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.25, height: 2.4, center: [2.2, 1.2, -6], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.25, height: 2.4, center: [2.2, 1.2, -9], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.25, height: 2.4, center: [2.2, 1.2, -12], color: [0.85, 0.85, 0.8]}
    # cubes at three depths
    - {shape: box, size: 0.9, center: [-0.9, 0.45, 2.5], rotate: [0, 30, 0], color: [0.3, 0.55, 0.9]}
    - {shape: box, size: 0.9, center: [1.0, 0.45, -4], rotate: [0, 20, 0], color: [0.35, 0.75, 0.4]}
    - {shape: box, size: 0.9, center: [-0.6, 0.45, -11], rotate: [0, 45, 0], color: [0.85, 0.3, 0.35]}
    - {shape: torus, radii: [0.5, 0.15], center: [1.1, 0.15, 2.2], color: [0.8, 0.7, 0.25]}
cameras:
  primary: {eye: [0, 2.2, 7], target: [0, 0.8, 0], up: [0, 1, 0], fov_y: 40,
            near: 1.5, far: 40, near_scale: focus, O: 0.0}
  # the observer places itself, from the side and a little above the camera's axis: the view
  # volume, the image plane, what the camera sees and, while it is near, the virtual eye in view
  observer: {framing: auto, azimuth: 35, elevation: 25, fov_y: 50}
sweep:
  frames: 120
  vary:
    cameras.primary.O: {from: 0.0, to: 1.0, ease: smoothstep}
panels: [primary, observer]
overlay:
  rays: {grid: [11, 6]}
  view_volume: {far: 22}   # drawn (and framed) to just past the last cubes, not to the far plane at 40
