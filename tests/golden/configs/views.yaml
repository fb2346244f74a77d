# Three observers in a grid, written as separate panels too.
name: views
image: {width: 240, height: 135}
layout: grid
output: {panels: separate}
scene:
  objects:
    - {shape: plane, size: [10, 14], center: [0, 0, -3], color: [0.42, 0.44, 0.46]}
    - {shape: sphere, radius: 0.8, center: [0, 0.8, 0], color: [0.9, 0.5, 0.3]}
    - {shape: cylinder, radius: 0.3, height: 1.6, center: [1.5, 0.8, -3], color: [0.85, 0.85, 0.8]}
cameras:
  primary: {eye: [0, 1.5, 5], target: [0, 0.7, 0], fov_y: 40, near: 1, far: 12, O: 0.4}
  observer: {eye: [5, 3.5, 9], target: [0, 1, 1], fov_y: 50, near: 0.3, far: 60}
  top: {eye: [0, 18, 3], target: [0, 0, 3], up: [0, 0, -1], fov_y: 50, near: 1, far: 60}
  side: {eye: [18, 2, 5], target: [0, 1.2, 5], fov_y: 45, near: 1, far: 60}
panels: [primary, observer, top, side]
overlay: {rays: {grid: [5, 3]}}
