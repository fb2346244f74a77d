# The canonical view volume (report eq. 2): what P(O) does to the scene.
#
# Look at: in the ndc panel every projection ray is parallel to z (the cube's
# depth axis), at every O: projecting has become dropping z. At O = 0 the
# frustum has become the cube, so the sphere near the camera swells and the
# far columns shrink and crowd against the far face (depth is compressed far
# away, see the depth panel); as O goes to 1 the mapping becomes affine and
# the scene keeps its proportions. The near face shows the picture: it is
# the image the rays land on.
name: ndc
image: {width: 640, height: 360}
scene:
  background: [0.05, 0.05, 0.07]
  objects:
    - {shape: plane, size: [12, 24], center: [0, -0.5, -6], color: [0.42, 0.44, 0.46]}
    - {shape: sphere, radius: 0.8, center: [0, 0.3, 0], color: [0.9, 0.5, 0.3]}
    - {shape: box, size: 0.8, center: [1.6, -0.1, -3], rotate: [0, 25, 0], color: [0.3, 0.55, 0.9]}
    - {shape: cylinder, radius: 0.3, height: 2.0, center: [-1.5, 0.5, -6], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.3, height: 2.0, center: [1.5, 0.5, -10], color: [0.85, 0.85, 0.8]}
cameras:
  primary: {eye: [0, 1.2, 5], target: [0, 0.2, 0], fov_y: 40, near: 1.5, far: 18}
  observer: {eye: [9, 5, 8], target: [0, 0.3, -2], fov_y: 50, near: 0.3, far: 80}
sweep:
  frames: 48
  vary:
    cameras.primary.O: {from: 0.0, to: 1.0, ease: smoothstep}
panels: [primary, observer, ndc, depth]
layout: grid
overlay:
  view_volume: {opacity: 0.08}
  rays: {grid: [8, 5], color_by: ndc-depth}
