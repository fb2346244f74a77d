# An off-axis screen camera with a slight oblique shear, seen by an observer: the
# screen outline and a sheared view volume.
name: offaxis
image: {width: 240, height: 135}
scene:
  objects:
    - {shape: plane, size: [8, 8], center: [0, 0.4, -4], color: [0.42, 0.44, 0.46]}
    - {shape: sphere, radius: 0.35, center: [0, 1.1, -1.5], color: [0.9, 0.5, 0.3]}
    - {shape: box, size: 0.6, center: [-1.0, 0.7, -3], rotate: [0, 30, 0], color: [0.3, 0.55, 0.9]}
cameras:
  primary:
    eye: [0.4, 1.3, 2.0]
    screen: {lower_left: [-0.8, 0.7, 0], lower_right: [0.8, 0.7, 0], upper_left: [-0.8, 1.6, 0]}
    near: 0.1
    far: 8
    O: 0.5
    projection: {oblique: {angle: 30, factor: 0.2}}
  observer: {eye: [4.5, 3.0, 4.5], target: [0, 1.1, -1.5], fov_y: 50, near: 0.2, far: 80}
panels: [primary, observer]
overlay: {rays: {grid: [4, 3]}}
