"""Speed goals and speed-against-accuracy studies, measured on the machine at
hand (never timed unit tests). Run from the checkout's root:
``python3 -m benchmarks.bench [--quick]`` for every category and its charts,
``python3 -m benchmarks.bench_tracer`` (and the other ``bench_*``) for a goal.
Not part of the installed package."""
