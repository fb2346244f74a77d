"""What one camera sees: every pixel traced, shaded (headlight Lambert) and
its AOVs measured, in bands of rows on the tracer's threads."""
