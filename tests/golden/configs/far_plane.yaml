# The report's far-plane sampling with its probes, at O = 1 (parallel rays,
# the virtual eye at infinity: an arrow at the panel's edge).
name: far_plane
image: {width: 320, height: 180}
scene:
  objects:
    - {shape: sphere, radius: 0.8, center: [0, 0.3, 0], color: [0.9, 0.5, 0.3]}
    - {shape: box, size: 0.8, center: [-1.4, 0.2, -1.5], color: [0.3, 0.55, 0.9]}
    - {shape: plane, size: [10, 10], center: [0, -0.5, -1], color: [0.42, 0.44, 0.46]}
cameras:
  primary: {eye: [0, 1.2, 5], target: [0, 0.2, 0], fov_y: 40, near: 1.2, far: 9, O: 1.0}
  observer: {eye: [8, 4, 4], target: [0, 0.3, 1], fov_y: 50, near: 0.3, far: 60}
panels: [primary, observer]
overlay:
  view_volume: {faces: false}
  rays: {sampling: far-plane, grid: [7, 4]}
