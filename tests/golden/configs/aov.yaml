# The EXR AOVs (half colour and normals, float depth and ids), primary only.
name: aov
image: {width: 160, height: 90}
output: {aovs: [depth, normal, object_id, coverage], exr: half}
scene:
  objects:
    - {shape: sphere, radius: 0.8, center: [0, 0.3, 0], color: [0.9, 0.5, 0.3]}
    - {shape: box, size: 0.8, center: [1.3, 0.0, -1.0], rotate: [0, 30, 0], color: [0.3, 0.55, 0.9]}
    - {shape: plane, size: [8, 8], center: [0, -0.5, -1], color: [0.42, 0.44, 0.46]}
cameras:
  primary: {eye: [0, 1.2, 5], target: [0, 0.2, 0], fov_y: 40, near: 1, far: 12, O: 0.5}
panels: [primary]
overlay: {labels: false}
