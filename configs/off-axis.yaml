# An off-axis screen (generalised perspective projection): the camera is a
# viewer's eye in front of a physical screen, given by three of its corners;
# the frustum always passes through the screen's edges, so the screen maps to
# the whole image while the eye moves (head tracking, as in mixed-reality and
# CAVE displays).
#
# Look at: the white rectangle in the observer panel is the screen; the view
# volume stays pinned to it while its apex (the eye) slides, so the frustum
# leans; in the primary panel the scene behind the screen shifts with
# parallax as a window would, the screen's frame never moving.
name: off-axis
image: {width: 640, height: 360}
scene:
  background: [0.05, 0.05, 0.07]
  objects:
    - {shape: plane, size: [8, 8], center: [0, 0.4, -4], color: [0.42, 0.44, 0.46]}
    - {shape: plane, size: [8, 4], center: [0, 2.4, -8], rotate: [90, 0, 0], color: [0.35, 0.38, 0.42]}
    - {shape: sphere, radius: 0.35, center: [0, 1.1, -1.5], color: [0.9, 0.5, 0.3]}
    - {shape: box, size: 0.6, center: [-1.0, 0.7, -3], rotate: [0, 30, 0], color: [0.3, 0.55, 0.9]}
    - {shape: cylinder, radius: 0.15, height: 1.6, center: [1.0, 1.2, -4.5], color: [0.85, 0.85, 0.8]}
cameras:
  primary:
    eye: [-0.8, 1.3, 2.0]
    screen: {lower_left: [-0.8, 0.7, 0], lower_right: [0.8, 0.7, 0], upper_left: [-0.8, 1.6, 0]}
    near: 0.1
    far: 10
  observer: {eye: [4.5, 3.0, 4.5], target: [0, 1.1, -1.5], fov_y: 50, near: 0.2, far: 80}
sweep:
  frames: 48
  vary:
    cameras.primary.eye: {from: [-0.8, 1.3, 2.0], to: [0.9, 1.0, 1.4], ease: smoothstep}
panels: [primary, observer]
overlay: {rays: {grid: [6, 4]}, view_volume: {opacity: 0.06}}
