# A lecture slide: a railway between two colonnades, four values of O on one
# Beamer frame (docs/lecture/slide.tex includes figure.pdf at its natural size).
#
# The rails and the columns run away from the camera: in perspective (O = 0)
# they meet towards a vanishing point, at O = 1 they stay parallel. The sheet
# is 14 cm wide at 300 dpi, the width of a 16:9 Beamer frame's text, and no
# text on it is below overlay.labels.min_text (7 pt) at that size.
name: lecture
theme: light
output: {animation: []}
figure: {O: [0, 0.33, 0.67, 1], columns: 2, width: 14cm, dpi: 300, vector: [pdf, svg]}
image: {width: 640, height: 360, samples: 1}
scene:
  objects:
    - {shape: box, size: [8, 0.1, 30], center: [0, -0.05, -9], color: [0.55, 0.6, 0.5]}
    # the track: two rails and their sleepers
    - {shape: box, size: [0.08, 0.12, 30], center: [-0.5, 0.06, -9], color: [0.45, 0.45, 0.5]}
    - {shape: box, size: [0.08, 0.12, 30], center: [0.5, 0.06, -9], color: [0.45, 0.45, 0.5]}
    - {shape: box, size: [1.6, 0.05, 0.2], center: [0, 0.02, 3], color: [0.5, 0.35, 0.25]}
    - {shape: box, size: [1.6, 0.05, 0.2], center: [0, 0.02, 0], color: [0.5, 0.35, 0.25]}
    - {shape: box, size: [1.6, 0.05, 0.2], center: [0, 0.02, -3], color: [0.5, 0.35, 0.25]}
    - {shape: box, size: [1.6, 0.05, 0.2], center: [0, 0.02, -6], color: [0.5, 0.35, 0.25]}
    - {shape: box, size: [1.6, 0.05, 0.2], center: [0, 0.02, -9], color: [0.5, 0.35, 0.25]}
    - {shape: box, size: [1.6, 0.05, 0.2], center: [0, 0.02, -12], color: [0.5, 0.35, 0.25]}
    # a colonnade on each side
    - {shape: cylinder, radius: 0.2, height: 2.4, center: [-2, 1.2, 2], color: [0.9, 0.86, 0.78]}
    - {shape: cylinder, radius: 0.2, height: 2.4, center: [-2, 1.2, -2], color: [0.9, 0.86, 0.78]}
    - {shape: cylinder, radius: 0.2, height: 2.4, center: [-2, 1.2, -6], color: [0.9, 0.86, 0.78]}
    - {shape: cylinder, radius: 0.2, height: 2.4, center: [-2, 1.2, -10], color: [0.9, 0.86, 0.78]}
    - {shape: cylinder, radius: 0.2, height: 2.4, center: [2, 1.2, 2], color: [0.9, 0.86, 0.78]}
    - {shape: cylinder, radius: 0.2, height: 2.4, center: [2, 1.2, -2], color: [0.9, 0.86, 0.78]}
    - {shape: cylinder, radius: 0.2, height: 2.4, center: [2, 1.2, -6], color: [0.9, 0.86, 0.78]}
    - {shape: cylinder, radius: 0.2, height: 2.4, center: [2, 1.2, -10], color: [0.9, 0.86, 0.78]}
cameras:
  primary: {title: camera, eye: [0, 1.6, 6], target: [0, 0.9, -4], fov_y: 40, near: 1.5, far: 14,
            near_scale: focus, O: 0.0}
  observer: {title: from the side, eye: [30, 14, 3], target: [0, 0.5, -4], fov_y: 40, near: 0.5, far: 200}
sweep:
  frames: 48
  vary:
    cameras.primary.O: {from: 0.0, to: 1.0, ease: smoothstep}
    cameras.observer.eye: {from: [30, 14, 3], to: [40, 16, 8], ease: smoothstep}
panels: [primary, observer]
overlay:
  rays: {grid: [6, 4], misses: true}
