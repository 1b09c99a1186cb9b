"""Benchmarks run by `agritwin bench NAME`; each module has add_arguments(parser) and run(args) -> int."""

BENCHMARKS: dict[str, str] = {
    "sim": "agritwin.bench.sim",
    "perception": "agritwin.bench.perception",
    "env": "agritwin.bench.env",
}
