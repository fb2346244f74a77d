# Dense projection rays, coloured by the distance they travel (the report's
# suggestion in its conclusion) and labelled with it.
#
# Look at: the colours of the rays ending on the sphere against those ending
# on the far wall; the labels (distance from the camera's eye to the hit);
# how, as O goes to 1, the rays straighten into parallels while the colours
# (the distances) barely change: projection, not distance, is what O alters.
name: rays
image: {width: 960, height: 540}
scene:
  background: [0.05, 0.05, 0.07]
  objects:
    - {shape: plane, size: [16, 30], center: [0, 0, -6], color: [0.45, 0.45, 0.48]}
    - {shape: plane, size: [16, 8], center: [0, 4, -12], rotate: [90, 0, 0], color: [0.35, 0.38, 0.42]}
    - {shape: sphere, radius: 1.0, center: [0, 1.0, 0], color: [0.9, 0.5, 0.3]}
    - {shape: box, size: [1.2, 2.0, 1.2], center: [-2.2, 1.0, -4], color: [0.3, 0.55, 0.9]}
    - {shape: cone, radius: 0.8, height: 2.0, center: [2.3, 1.0, -2.5], color: [0.4, 0.8, 0.45]}
cameras:
  primary: {eye: [0, 2.0, 7], target: [0, 1.0, 0], fov_y: 40, near: 1.5, far: 30}
  observer: {eye: [11, 6, 8], target: [0, 1, -1.5], fov_y: 50, near: 0.5, far: 100}
sweep:
  frames: 60
  vary:
    cameras.primary.O: {from: 0.0, to: 1.0, ease: smoothstep}
panels: [primary, observer]
overlay:
  view_volume: {faces: false}
  rays: {grid: [16, 9], color_by: distance, colormap: plasma, labels: true, marker_radius: 2.5, width: 1.2}
