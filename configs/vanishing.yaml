# Why parallel lines converge: a railway and a row of boxes recede from the
# camera, and their edges, extended, meet at vanishing points.
#
# Look at: three families of parallel edges (along the track, across it, and
# upright), each in its own colour, their dashed extensions meeting at the
# family's vanishing point, and the horizon, where the ground's directions
# vanish. As O rises the centre of projection recedes (the observer shows the
# real camera and the virtual eye, joined by their distance d O / (1 - O)),
# the vanishing point along the track slides out of the picture, its distance
# growing like 1 / (1 - O), and at O = 1 every family is parallel: its point
# is at infinity and the horizon is gone. The feature edges show hidden lines
# dashed, as an engineering drawing does.
name: vanishing
output: {animation: [mp4]}
image: {width: 640, height: 360, samples: 1}
scene:
  objects:
    - {shape: box, size: [12, 0.1, 40], center: [0, -0.05, -14], color: [0.5, 0.55, 0.45]}
    - {shape: box, size: [0.1, 0.14, 40], center: [-0.6, 0.07, -14], color: [0.55, 0.55, 0.6]}
    - {shape: box, size: [0.1, 0.14, 40], center: [0.6, 0.07, -14], color: [0.55, 0.55, 0.6]}
    - {shape: box, size: [1, 1.2, 1.4], center: [-2.4, 0.6, -1], color: [0.85, 0.45, 0.3]}
    - {shape: box, size: [1, 1.2, 1.4], center: [-2.4, 0.6, -5], color: [0.85, 0.45, 0.3]}
    - {shape: box, size: [1, 1.2, 1.4], center: [-2.4, 0.6, -9], color: [0.85, 0.45, 0.3]}
    - {shape: box, size: [1, 1.2, 1.4], center: [2.4, 0.6, -3], color: [0.3, 0.55, 0.85]}
    - {shape: box, size: [1, 1.2, 1.4], center: [2.4, 0.6, -7], color: [0.3, 0.55, 0.85]}
cameras:
  primary: {eye: [0.8, 1.7, 5], target: [0, 0.9, -6], fov_y: 50, near: 0.5, far: 60, near_scale: focus, O: 0.0}
  observer: {title: from above and aside, eye: [22, 14, 8], target: [0, 0.5, -2], fov_y: 45, near: 0.5,
             far: 200}
sweep:
  frames: 48
  vary:
    cameras.primary.O: {from: 0.0, to: 1.0, ease: smoothstep}
panels: [primary, observer]
overlay:
  rays: false
  vanishing: {directions: auto, horizon: true}
  edges: {hidden: dashed}
  virtual_eye: {camera: true}
