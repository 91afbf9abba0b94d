"""Speed figures for `make bench` (never timed tests): each bench_<area>.py exposes main()."""
