# The stability suite (issue 27 §2; docs/stability.md): the stiff and extreme cases of every numerical part, each a
# row of one table (table.hpp). Label "stability" (ctest -L stability); in the default ctest. Each case writes its
# rows into rows/; stability_table (the fixture's cleanup, after every case) joins them into table.md and table.csv
# here, and into $FACELIGHT_STABILITY_TABLE when set.
add_executable(stability_test table.cpp motion_rows.cpp light_rows.cpp tonemap_rows.cpp sh_rows.cpp sky_rows.cpp
                              geo_rows.cpp photometry_rows.cpp)
target_link_libraries(stability_test PRIVATE facelight_motion facelight_light facelight_tonemap facelight_output
                                             facelight_sh facelight_sky facelight_geo facelight_photometry GTest::gtest)
set(rows "${CMAKE_CURRENT_BINARY_DIR}/rows")
gtest_discover_tests(stability_test DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 300 LABELS stability ENVIRONMENT "FACELIGHT_STABILITY_ROWS=${rows}"
                                FIXTURES_REQUIRED stability_rows)
add_test(NAME stability_table
         COMMAND stability_test --collect ${rows} ${CMAKE_CURRENT_BINARY_DIR}/table.md
                 ${CMAKE_CURRENT_BINARY_DIR}/table.csv)
set_tests_properties(stability_table PROPERTIES LABELS stability FIXTURES_CLEANUP stability_rows)
