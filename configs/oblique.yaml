# Oblique projection (the report's "future expansion"): a shear in eye space,
# composed with P(O). At O = 1 this is the draughtsman's cabinet projection:
# the unit cube's front face is seen true, its receding edges go off at 45
# degrees at half their length.
#
# Look at: the front faces of the cubes keep their shape while their depth
# is drawn sideways; the view volume becomes a parallelepiped (observer
# panel), and the projection rays are still parallel at O = 1, but no longer
# perpendicular to the image plane. The sweep turns the receding angle from
# 0 to 90 degrees.
name: oblique
image: {width: 640, height: 360}
scene:
  background: [0.05, 0.05, 0.07]
  objects:
    - {shape: box, size: 1.0, center: [0, 0, 0], color: [0.3, 0.55, 0.9]}
    - {shape: box, size: 1.0, center: [-1.8, 0, -1.5], color: [0.4, 0.8, 0.45]}
    - {shape: box, size: 1.0, center: [1.8, 0, -3], color: [0.85, 0.3, 0.35]}
    - {shape: plane, size: [10, 14], center: [0, -0.5, -2], color: [0.42, 0.44, 0.46]}
cameras:
  primary: {eye: [0, 0, 6], target: [0, 0, 0], fov_y: 40, near: 2, far: 14, O: 1.0,
            projection: {oblique: {angle: 45, factor: 0.5}}}
  observer: {eye: [9, 6, 9], target: [0, 0, -1], fov_y: 50, near: 0.3, far: 80}
sweep:
  frames: 37
  vary:
    cameras.primary.projection.oblique.angle: {from: 0, to: 90}
panels: [primary, observer]
overlay: {rays: {grid: [7, 4]}, view_volume: {opacity: 0.08}}
