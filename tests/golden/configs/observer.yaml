# Primary and observer with every overlay at its default; two frames, so the
# second highlights the matrix entries that changed.
name: observer
image: {width: 320, height: 180}
scene:
  objects:
    - {shape: plane, size: [12, 14], center: [0, -0.5, -2], color: [0.42, 0.44, 0.46]}
    - {shape: sphere, radius: 0.8, center: [0, 0.3, 0], color: [0.9, 0.5, 0.3]}
    - {shape: box, size: 0.8, center: [1.6, -0.1, -2], rotate: [0, 25, 0], color: [0.3, 0.55, 0.9]}
cameras:
  primary: {eye: [0, 1.2, 5], target: [0, 0.2, 0], fov_y: 40, near: 1.2, far: 12}
  observer: {eye: [7, 4, 7], target: [0, 0.3, 1.5], fov_y: 50, near: 0.3, far: 60}
sweep: {frames: 2, vary: {cameras.primary.O: [0.0, 0.6]}}
panels: [primary, observer]
overlay: {rays: {grid: [6, 4]}}
