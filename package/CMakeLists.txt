# The package (docs/package.md): `cmake --install` rules for what a unit in the field runs, and CPack's DEB generator
# around them (`./run package`: build/package/facelight_<version>_<arch>.deb). The prefix is the package's /usr: the
# installed programs find their data in ${CMAKE_INSTALL_FULL_DATADIR}/facelight (cmake/build_paths/install_paths.cpp),
# so configure with -DCMAKE_INSTALL_PREFIX=/usr for a package (cpack refuses another prefix, package/cpack_options.cmake).
# Configuration goes to /etc and the systemd files to /lib whatever the prefix (stage with DESTDIR, not --prefix).

# The programs a field engineer runs on the unit. Left out: the evaluations and reports (facelight-eval, -sim, -report,
# -faceeval, -facemodel, -imueval, -stageeval, -shreport, -tageval: they need ../shared's data sets or the checkout),
# facelight-renderdemo and facelight-bake (desk tools; bake pulls Embree and assimp onto the unit).
set(FACELIGHT_PACKAGE_PROGRAMS facelightd facelightctl facelight-record facelight-export facelight-calibrate
                               facelight-sun)
set(programs "")
foreach(p IN LISTS FACELIGHT_PACKAGE_PROGRAMS)
  if(TARGET ${p})  # (FACELIGHT_PARTS may leave some out)
    list(APPEND programs ${p})
  endif()
endforeach()
if(NOT programs)
  return()
endif()
# `cmake --build B --target facelight_package_programs`: what the package ships, and nothing else.
add_custom_target(facelight_package_programs DEPENDS ${programs})
install(TARGETS ${programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# Relocations resolved and made read-only at start (lintian's hardening-no-bindnow; a link option only, no object
# changes). _FORTIFY_SOURCE is left out: it would compile the packaged objects apart from the tested ones.
foreach(p IN LISTS programs)
  target_link_options(${p} PRIVATE "LINKER:-z,now")
endforeach()

# Data: /usr/share/facelight. The dlib landmark model is libdlib-data's (/usr/share/dlib/...): a dependency, not a copy.
set(datadir ${CMAKE_INSTALL_DATADIR}/facelight)
install(FILES ${CMAKE_SOURCE_DIR}/assets/face_model.flfm ${CMAKE_SOURCE_DIR}/assets/direction_map.fldm
        DESTINATION ${datadir})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/assets/models/ DESTINATION ${datadir}/models FILES_MATCHING PATTERN "*.flprt")
# Every board file with its calibrations, to copy to /etc/facelight/board.toml on a board that is not the dev kit.
# (Their schema, board/README.md, is the documentation's board.md.)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/board/ DESTINATION ${datadir}/boards
        FILES_MATCHING PATTERN "*.toml" PATTERN "*.yaml")

# systemd: the unit (/lib, where bookworm's packages put units), the user and the configuration folder.
install(FILES ${CMAKE_SOURCE_DIR}/systemd/facelightd.service DESTINATION /lib/systemd/system)
install(FILES ${CMAKE_SOURCE_DIR}/systemd/facelight.sysusers.conf DESTINATION lib/sysusers.d
        RENAME facelight.conf)
install(FILES ${CMAKE_SOURCE_DIR}/systemd/facelight.tmpfiles.conf DESTINATION lib/tmpfiles.d
        RENAME facelight.conf)

# Configuration (conffiles): the unit's options and the dev kit's board file with its calibrations, as
# /etc/facelight/board.toml (its calibration paths are relative to its folder).
set(conffiles /etc/facelight/facelightd.env /etc/facelight/board.toml)
install(FILES ${CMAKE_SOURCE_DIR}/systemd/facelightd.env DESTINATION /etc/facelight)
install(FILES ${CMAKE_SOURCE_DIR}/board/devkit.toml DESTINATION /etc/facelight RENAME board.toml)
file(GLOB calibrations RELATIVE ${CMAKE_SOURCE_DIR}/board/calibration CONFIGURE_DEPENDS
     ${CMAKE_SOURCE_DIR}/board/calibration/devkit_*.yaml)
foreach(c IN LISTS calibrations)
  install(FILES ${CMAKE_SOURCE_DIR}/board/calibration/${c} DESTINATION /etc/facelight/calibration)
  list(APPEND conffiles /etc/facelight/calibration/${c})
endforeach()
list(JOIN conffiles "\n" conffiles_text)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/debian/conffiles "${conffiles_text}\n")

# Manual pages: what each program is, its --help for the options (package/program.1.in), compressed as dh does.
set(man_facelightd "the unit's daemon: the scene's light from the user's face, in world directions"
    "reads the front and back cameras, the IMU and the panel named by a board file (or a recording, as hardware),
estimates the light from the user's face, turns it into world directions, checks it against the astronomical sun
and draws the virtual find on the marker. Under systemd it runs as facelightd.service.")
set(man_facelightctl "ask the running facelightd"
    "sends status, light, ping, snapshot or record requests to the daemon's diagnostics socket.")
set(man_facelight-record "record camera streams into a facelight recording"
    "records V4L2 cameras, a fake device playing a recording, or a re-cut of one, into a recording.")
set(man_facelight-export "recording frames to PNG files and an MJPG/AVI video"
    "exports the frames of a recording's streams.")
set(man_facelight-calibrate "camera intrinsics and distortion from chessboard views"
    "calibrates a camera from a folder of images, a live V4L2 device or a recording, into OpenCV calibration YAML.")
set(man_facelight-sun "the sun's position for a site and a time (NREL SPA)"
    "gives the topocentric solar position for a site and an ISO 8601 time.")
set(MAN_EXTRA_facelightd ".SH FILES
.TP
.I /etc/facelight/board.toml
the unit's board file (the systemd unit's
.BR \\-\\-board )
.TP
.I /etc/facelight/facelightd.env
the unit's further options
.TP
.I /usr/share/facelight/face_model.flfm
the face model (the default of
.BR \\-\\-face\\-model )
.TP
.I /var/lib/facelight/recordings
the unit's recordings
")
foreach(p IN LISTS programs)
  list(GET man_${p} 0 MAN_SUMMARY)
  list(GET man_${p} 1 MAN_DESCRIPTION)
  string(REPLACE "-" "\\-" MAN_NAME "${p}")
  string(TOUPPER "${p}" MAN_TITLE)
  set(MAN_DESCRIPTION ".B ${MAN_NAME}\n${MAN_DESCRIPTION}")
  set(MAN_EXTRA "${MAN_EXTRA_${p}}")
  configure_file(program.1.in ${CMAKE_CURRENT_BINARY_DIR}/man/${p}.1 @ONLY)
  execute_process(COMMAND gzip -9nc ${CMAKE_CURRENT_BINARY_DIR}/man/${p}.1
                  OUTPUT_FILE ${CMAKE_CURRENT_BINARY_DIR}/man/${p}.1.gz COMMAND_ERROR_IS_FATAL ANY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/man/${p}.1.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
endforeach()

# Documentation: /usr/share/doc/facelight (the unit's Documentation= is its README.md), Debian's copyright and the
# changelog, compressed as Debian's tools do (gzip -9n).
set(docdir ${CMAKE_INSTALL_DATADIR}/doc/facelight)
install(FILES ${CMAKE_SOURCE_DIR}/README.md ${CMAKE_SOURCE_DIR}/docs/daemon.md ${CMAKE_SOURCE_DIR}/docs/package.md
              ${CMAKE_CURRENT_SOURCE_DIR}/copyright DESTINATION ${docdir})
install(FILES ${CMAKE_SOURCE_DIR}/board/README.md DESTINATION ${docdir} RENAME board.md)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/changelog)
execute_process(COMMAND gzip -9nc ${CMAKE_CURRENT_SOURCE_DIR}/changelog
                OUTPUT_FILE ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz COMMAND_ERROR_IS_FATAL ANY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/changelog.gz DESTINATION ${docdir})
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/changelog top LIMIT_COUNT 1)
if(NOT top MATCHES "^facelight \\(${PROJECT_VERSION}\\) ")
  message(FATAL_ERROR "package/changelog's first entry is not project(VERSION ${PROJECT_VERSION}): ${top}")
endif()

# ---- CPack: the .deb ---------------------------------------------------------------------------------------------
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME facelight)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "facelight maintainers <maintainers@users.noreply.facelight.example>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "scene light from the user's face for a field AR unit")
# (the extended description alone: CPack puts the summary before it; lines of at most 80 columns)
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "The firmware of a hand-held augmented-reality unit for excavation sites.
facelightd reads the direction of the sun and the sky from the shading of the
user's face in the front camera, turns it into world directions with the IMU
and the compass, checks it against the astronomical sun, and draws a virtual
find on the marker the back camera sees, lit by that light. It runs as the
systemd unit facelightd.service from /etc/facelight/board.toml.
facelightctl asks the running daemon; facelight-record, facelight-export,
facelight-calibrate and facelight-sun record and export sessions, calibrate
cameras and give the solar position.")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # facelight_<version>_<arch>.deb
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_STRIP_FILES ON)
# The libraries' packages from dpkg-shlibdeps; beside them what is opened at run time, not linked: the landmark model,
# Mesa's EGL and its drivers (v3d on the board, llvmpipe without a GPU), and the tools of the maintainer scripts.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS
    "libdlib-data, libegl-mesa0, libgl1-mesa-dri, systemd, init-system-helpers (>= 1.54~)")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/postinst ${CMAKE_CURRENT_SOURCE_DIR}/debian/prerm
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/postrm ${CMAKE_CURRENT_BINARY_DIR}/debian/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
endif()
configure_file(strip_sections.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/strip_sections.cmake @ONLY)
set(CPACK_PRE_BUILD_SCRIPTS ${CMAKE_CURRENT_BINARY_DIR}/strip_sections.cmake)
set(CPACK_PROJECT_CONFIG_FILE ${CMAKE_CURRENT_BINARY_DIR}/cpack_options.cmake)
configure_file(cpack_options.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/cpack_options.cmake @ONLY)
include(CPack)
