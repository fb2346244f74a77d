# Every analytic shape, primary panel only, 4 samples per pixel.
name: shapes
image: {width: 320, height: 180, samples: 4}
scene:
  background: [0.05, 0.05, 0.07]
  objects:
    - {shape: plane, size: [12, 12], center: [0, -0.5, -2], color: [0.42, 0.44, 0.46]}
    - {shape: sphere, radius: 0.6, center: [-2.2, 0.1, 0], color: [0.9, 0.5, 0.3]}
    - {shape: box, size: [0.9, 0.7, 0.9], center: [-0.8, -0.15, 0], rotate: [0, 30, 0], color: [0.3, 0.55, 0.9]}
    - {shape: cylinder, radius: 0.4, height: 1.2, center: [0.5, 0.1, 0], color: [0.85, 0.85, 0.8]}
    - {shape: cone, radius: 0.45, height: 1.1, center: [1.7, 0.05, 0], color: [0.4, 0.8, 0.45]}
    - {shape: torus, radii: [0.5, 0.15], center: [-1.5, 0.4, -1.8], rotate: [60, 0, 0], color: [0.8, 0.7, 0.25]}
    - {shape: capsule, radius: 0.3, height: 1.3, center: [0.9, 0.15, -2], rotate: [0, 0, 70], color: [0.7, 0.4, 0.8]}
cameras:
  primary: {eye: [0, 1.6, 5], target: [0, 0, -0.5], fov_y: 40, near: 1, far: 20, O: 0.3}
panels: [primary]
