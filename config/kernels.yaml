# Which ray kernels a simulation runs (sim/sensors/raycast.py, sim/sensors/kernel_loading.py).
# Every set gives bit-identical results; $IDIOTYPIC_RAY_KERNELS (c, numba or numpy) overrides
# `kernels`. The same compiler and cflags build Stage's raster walks (sim/contacts/raster_kernels.c).
# c: sim/sensors/ray_kernels.c, compiled with `compiler` and `cflags` on first use into the
#    derived-data cache (sim/sensors/ray_native.py), then loaded in a few milliseconds. Without a
#    working compiler the numba kernels are used instead, then numpy.
# numba: about twice as fast as numpy, but loading them costs a process about a second, so a
#    simulation planned shorter than numba_min_ticks ticks runs numpy and never imports numba;
#    a longer one starts on numpy while a thread loads numba.
kernels: c
compiler: cc
# IEEE arithmetic as the numpy reference does it: no fast-math, no fused multiply-add.
cflags: [-O2, -fno-fast-math, -ffp-contract=off, -fPIC, -shared]
numba_min_ticks: 3000
