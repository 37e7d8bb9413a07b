# The package (docs/package.md), label "package": the data folder's run-time choice (a unit test), and in a full
# build the install's file list, the installed and the build tree's facelightd defaults and the maintainer scripts
# (check_package.sh; a few seconds: no cpack, no compression).
set_property(DIRECTORY PROPERTY LABELS package)
facelight_add_test(install_paths_test SOURCES install_paths_test.cpp LIBS facelight_install_paths)

if(NOT FACELIGHT_UNIT_TESTS_ONLY AND TARGET facelight_package_programs)
  add_test(NAME package_install_check
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_package.sh ${CMAKE_COMMAND} ${CMAKE_BINARY_DIR}
                   ${CMAKE_SOURCE_DIR} ${CMAKE_INSTALL_PREFIX} ${FACELIGHT_INSTALL_DATADIR} ${PROJECT_VERSION})
  set_tests_properties(package_install_check PROPERTIES TIMEOUT 120)
endif()
