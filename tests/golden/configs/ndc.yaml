# The ndc panel: the scene warped by P(O) into the canonical view volume,
# with parallel rays, beside the primary panel.
name: ndc
image: {width: 240, height: 135}
scene:
  objects:
    - {shape: plane, size: [12, 16], center: [0, -0.5, -3], color: [0.42, 0.44, 0.46]}
    - {shape: sphere, radius: 0.8, center: [0, 0.3, 0], color: [0.9, 0.5, 0.3]}
    - {shape: box, size: 0.8, center: [1.4, -0.1, -2.5], rotate: [0, 25, 0], color: [0.3, 0.55, 0.9]}
cameras:
  primary: {eye: [0, 1.2, 5], target: [0, 0.2, 0], fov_y: 40, near: 1.5, far: 12, O: 0.3}
panels: [primary, ndc]
overlay: {rays: {grid: [5, 3], color_by: ndc-depth}}
