# The ground renderer of the field session (firmware/synth): radiometric, geometric and determinism oracles.
facelight_add_test(ground_render_test SOURCES ground_render_test.cpp LIBS facelight_synth facelight_sky facelight_sh
                   facelight_tracking)
facelight_add_benchmark(bench_ground_render SOURCES bench_ground_render.cpp LIBS facelight_synth)
