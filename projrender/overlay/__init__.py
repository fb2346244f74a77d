"""The primary camera at work: its view volume, image plane, sampled
projection rays and virtual eye in world space, their colours, and how they
are drawn into a panel (its own, an observer's, the ndc panel's)."""
