# Several viewpoints on one camera (the report's "multiple camera
# perspectives"): from behind and to the side, from above, and from the side.
#
# Look at: from the top, the frustum's outline turning from a wedge into a
# strip; from the side, the virtual eye sliding back along the camera's axis
# as O grows; from behind, the picture forming on the near plane.
name: views
image: {width: 640, height: 360}
layout: grid
scene:
  background: [0.05, 0.05, 0.07]
  objects:
    - {shape: plane, size: [14, 24], center: [0, 0, -5], color: [0.42, 0.44, 0.46]}
    - {shape: sphere, radius: 0.9, center: [0, 0.9, 0], color: [0.9, 0.5, 0.3]}
    - {shape: box, size: 1.0, center: [-1.8, 0.5, -3], rotate: [0, 30, 0], color: [0.3, 0.55, 0.9]}
    - {shape: cylinder, radius: 0.35, height: 2.0, center: [1.8, 1.0, -5], color: [0.85, 0.85, 0.8]}
    - {shape: capsule, radius: 0.35, height: 1.6, center: [1.2, 0.8, -1], color: [0.4, 0.8, 0.45]}
cameras:
  primary: {eye: [0, 1.6, 6], target: [0, 0.8, 0], fov_y: 40, near: 1.2, far: 16}
  # each observer frames the lesson by itself; top and side are orthographic (O: 1), as drawings are
  observer: {framing: auto, azimuth: 35, elevation: 25, fov_y: 50}
  top: {framing: auto, azimuth: 0, elevation: 90, O: 1}
  side: {framing: auto, azimuth: 90, elevation: 0, O: 1}
sweep:
  frames: 60
  vary:
    cameras.primary.O: {from: 0.0, to: 0.9, ease: smoothstep}
panels: [primary, observer, top, side]
overlay:
  rays: {grid: [9, 5]}
