# Rays coloured by depth with a legend, per-ray labels, misses (the sky) drawn; the
# virtual eye on the panel (O = 0.5).
name: rays_colour
image: {width: 320, height: 180}
scene:
  objects:
    - {shape: sphere, radius: 0.8, center: [0, 0.3, 0], color: [0.9, 0.5, 0.3]}
    - {shape: cone, radius: 0.5, height: 1.2, center: [1.5, 0.1, -1.5], color: [0.4, 0.8, 0.45]}
    - {shape: plane, size: [10, 10], center: [0, -0.5, -2], color: [0.42, 0.44, 0.46]}
    - {shape: plane, size: [10, 4], center: [0, 1.5, -5], rotate: [90, 0, 0], color: [0.35, 0.38, 0.42]}
cameras:
  primary: {eye: [0, 0.8, 5], target: [0, 0.2, 0], fov_y: 40, near: 1.2, far: 10, O: 0.5}
  observer: {eye: [9, 3, 10], target: [0, 0.3, 4], fov_y: 55, near: 0.3, far: 80}
panels: [primary, observer]
overlay:
  image_plane: false
  rays: {grid: [6, 4], color_by: depth, colormap: viridis, labels: true, misses: true}
