"""The simulated sensors and the ray casting under them.

- raycast.py: `RayGeometry` (the laser, sonars and camera occlusion cast rays against it) and
  the choice of ray kernel set; kernel_loading.py decides which set a simulation runs;
- ray_native.py (the C kernels of ray_kernels.c, compiled once per content), ray_kernels.py
  (numba) and ray_reference.py (numpy, the reference): bit-identical kernel sets;
- camera.py: the pinhole blob camera (`camera_model: pinhole`); blobfinder.py: Stage 2.0.1's
  column blob finder (`camera_model: stage`).

The contact model stage-2.0.1 gives the laser and sonars Stage's occupancy raster to trace
instead (sim/contacts/raster.py).
"""
