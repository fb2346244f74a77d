"""Files: atomic writers (PNG, EXR, JSON, text), the ffmpeg encoders, vector
documents, the registry of animation and vector formats, the output folder
(checks, its lock, stale files) and the manifest's shared readers. Takes
arrays, paths and plain records; knows no config."""
