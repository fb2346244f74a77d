# The dolly zoom (Hitchcock's Vertigo shot) is the `focus` near-plane scale:
# as O goes from 0 to 1 the virtual eye backs away along the axis while the
# plane at the focus distance keeps exactly its size in the image.
#
# Look at: the subject (the figure at the target, on the focus plane) stays
# put, frame after frame, while the background (the far wall and columns)
# grows and the foreground shrinks: perspective flattens into orthography.
# In the observer the view volume's cross-section at the subject is fixed
# while its apex (the virtual eye) recedes.
name: dolly-zoom
image: {width: 640, height: 360}
scene:
  background: [0.05, 0.05, 0.07]
  objects:
    - {shape: plane, size: [14, 40], center: [0, -1, -10], color: [0.42, 0.44, 0.46]}
    - {shape: capsule, radius: 0.35, height: 1.8, center: [0, -0.1, 0], color: [0.9, 0.5, 0.3]}
    - {shape: sphere, radius: 0.25, center: [0, 1.1, 0], color: [0.95, 0.8, 0.6]}
    - {shape: plane, size: [14, 8], center: [0, 3, -18], rotate: [90, 0, 0], color: [0.35, 0.38, 0.42]}
    - {shape: cylinder, radius: 0.3, height: 3, center: [-2.5, 0.5, -8], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.3, height: 3, center: [2.5, 0.5, -8], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.3, height: 3, center: [-2.5, 0.5, -14], color: [0.85, 0.85, 0.8]}
    - {shape: cylinder, radius: 0.3, height: 3, center: [2.5, 0.5, -14], color: [0.85, 0.85, 0.8]}
    - {shape: box, size: 0.5, center: [1.0, -0.75, 2.5], color: [0.3, 0.55, 0.9]}
cameras:
  primary: {eye: [0, 0.3, 6], target: [0, 0.3, 0], fov_y: 45, near: 0.5, far: 40, near_scale: focus}
  observer: {eye: [14, 6, 8], target: [0, 0, -2], fov_y: 50, near: 0.3, far: 120}
sweep:
  frames: 48
  vary:
    cameras.primary.O: {from: 0.0, to: 0.95, ease: smoothstep}
panels: [primary, observer]
overlay: {rays: {grid: [7, 4]}, view_volume: {opacity: 0.06}}
