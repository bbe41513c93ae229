# Installing Decant like a Debian program, and building its .deb with CPack:
#   cmake --build --preset release --target package   ->  build/decant_<version>_<arch>.deb
#
# Layout under the prefix (/usr for the package): the three programs in bin/, the networks'
# libtorch plugin in lib/<triplet>/decant (core/learning/CMakeLists.txt), the resources in
# share/decant/resources (where FindResourceDir looks, beside the executable's ../share), the
# desktop entry, icon and AppStream metainfo where desktops and software centres look for them,
# and the Debian copyright file.
include(GNUInstallDirs)

set(DECANT_APP_ID io.github.decant.Decant)

foreach(program decant-cli decant decant-sim-node)
  if(TARGET ${program})
    install(TARGETS ${program} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

# Must stay ${CMAKE_INSTALL_DATADIR}/decant/resources beside bin/: core/base/src/resources.cpp.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/
        DESTINATION ${CMAKE_INSTALL_DATADIR}/decant/resources)
if(DECANT_BUILD_GUI)
  install(FILES ${PROJECT_SOURCE_DIR}/packaging/${DECANT_APP_ID}.desktop
          DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
  install(FILES ${PROJECT_SOURCE_DIR}/packaging/${DECANT_APP_ID}.svg
          DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps)
  install(FILES ${PROJECT_SOURCE_DIR}/packaging/${DECANT_APP_ID}.metainfo.xml
          DESTINATION ${CMAKE_INSTALL_DATADIR}/metainfo)
endif()
install(FILES ${PROJECT_SOURCE_DIR}/packaging/copyright
        DESTINATION ${CMAKE_INSTALL_DOCDIR})

# Debian wants the changelog compressed, reproducibly (no name or time stamp in the gzip header).
set(DECANT_CHANGELOG_GZ ${PROJECT_BINARY_DIR}/packaging/changelog.gz)
add_custom_command(
  OUTPUT ${DECANT_CHANGELOG_GZ}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/packaging
  COMMAND gzip -9n -c ${PROJECT_SOURCE_DIR}/packaging/changelog > ${DECANT_CHANGELOG_GZ}
  DEPENDS ${PROJECT_SOURCE_DIR}/packaging/changelog
  COMMENT "Compressing the Debian changelog")
set(DECANT_PACKAGING_OUTPUTS ${DECANT_CHANGELOG_GZ})
install(FILES ${DECANT_CHANGELOG_GZ} DESTINATION ${CMAKE_INSTALL_DOCDIR})

# Manual pages from each program's own --help, so they never drift from it (help2man).
find_program(HELP2MAN help2man)
if(HELP2MAN)
  set(man_programs decant-cli)
  set(man_names "pour a chosen amount of liquid with a robot, headless")
  if(TARGET decant-sim-node)
    list(APPEND man_programs decant-sim-node)
    list(APPEND man_names "the simulated pouring rig on Baxter's ROS topics")
  endif()
  if(TARGET decant)
    list(APPEND man_programs decant)
    list(APPEND man_names "the Decant desktop application")
  endif()
  foreach(program name IN ZIP_LISTS man_programs man_names)
    set(page ${PROJECT_BINARY_DIR}/packaging/${program}.1.gz)
    # The GUI parses --help after QApplication starts: it needs a platform, never a display.
    add_custom_command(
      OUTPUT ${page}
      COMMAND ${CMAKE_COMMAND} -E env QT_QPA_PLATFORM=offscreen
              ${HELP2MAN} --no-info --section 1 --name ${name}
              --output ${PROJECT_BINARY_DIR}/packaging/${program}.1 $<TARGET_FILE:${program}>
      COMMAND gzip -9n -f ${PROJECT_BINARY_DIR}/packaging/${program}.1
      DEPENDS ${program}
      COMMENT "Writing the manual page of ${program}"
      VERBATIM)
    list(APPEND DECANT_PACKAGING_OUTPUTS ${page})
    install(FILES ${page} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
  endforeach()
else()
  message(STATUS "help2man not found: the install has no manual pages")
endif()
add_custom_target(decant-packaging-files ALL DEPENDS ${DECANT_PACKAGING_OUTPUTS})

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME decant)
set(CPACK_PACKAGE_VENDOR "The Decant developers")
set(CPACK_PACKAGE_CONTACT "The Decant developers <maintainers@users.noreply.decant.example>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "robot pouring from what its cameras see")
# Debian wraps the extended description at 80 columns: each line here stays under it.
set(CPACK_PACKAGE_DESCRIPTION
    "Decant pours a chosen amount of liquid with a robot (Baxter over ROS1,
or its built-in simulator). It estimates the volume poured from colour,
depth and thermal images with a hidden Markov model and steers the wrist
with a PD controller, re-implementing Schenck and Fox, Visual Closed-Loop
Control for Pouring Liquids (ICRA 2017). The package holds the desktop
application (decant), the headless tools (decant-cli), the simulator as a
ROS node (decant-sim-node), and the trained detector and volume networks.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE https://github.com/decant/decant)
# The shared libraries' packages come from dpkg-shlibdeps; what it cannot see is listed here:
# Qt's platform plugins (loaded at run time) and the fast BLAS libtorch multiplies with.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "qt6-qpa-plugins")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "libopenblas0-openmp")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "ros-core")
include(CPack)
