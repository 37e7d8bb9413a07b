# facelight_photometry's oracle tests (docs/photometry.md): the response and exposure arithmetic both ways at the
# extremes, the face's absolute light on a synthetic face, CCT against CIE illuminants, ΔE2000 against Sharma, Wu &
# Dalal's 34 pairs, the clear-sky sun against the Kasten–Young and IES formulas (and render/sky's spectral model),
# the shadow ratio and the Debevec–Malik recovery on a synthetic bracket.
facelight_add_test(photometry_test SOURCES response_test.cpp colour_test.cpp face_light_test.cpp daylight_test.cpp
                   recovery_test.cpp marker_reference_test.cpp LIBS facelight_photometry facelight_sky)
