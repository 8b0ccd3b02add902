# Benchmarks print figures as JSON lines; each module adds its programs here.
bench_programs = {}
