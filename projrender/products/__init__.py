"""What is made of a complete sweep: the animations, the figure sheet and
the explorer page."""
