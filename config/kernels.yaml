# When a simulation loads the numba ray kernels (sim/kernel_loading.py). Loading them costs a
# process about a second once; they then cast rays about twice as fast as the numpy reference,
# with bit-identical results. $IDIOTYPIC_RAY_KERNELS (numba or numpy) overrides this choice.
numba_min_ticks: 3000  # a simulation planned shorter than this many ticks never loads numba
