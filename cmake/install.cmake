# Installs Sandpile where a Debian user looks for it (GNUInstallDirs):
#   bin/sandpile, bin/sandpile-gui, bin/sandpile-pvbatch (pvbatch with ParaView's Python)
#   share/sandpile/scenes/ (the example scenes), share/sandpile/paraview/open_run.py
#   share/applications/sandpile.desktop, share/icons/hicolor/scalable/apps/sandpile.svg
#   share/doc/sandpile/ (README, CHANGELOG, docs)
# and makes `cpack -G DEB` build a package whose dependencies are the Debian
# packages of the shared libraries the binaries link (dpkg-shlibdeps).
include(GNUInstallDirs)

if(TARGET sandpile)
  install(TARGETS sandpile RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
if(TARGET sandpile-gui)
  install(TARGETS sandpile-gui RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES ${PROJECT_SOURCE_DIR}/resources/desktop/sandpile.desktop DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
  install(FILES ${PROJECT_SOURCE_DIR}/resources/desktop/sandpile.svg
          DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps)
endif()
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/pvbatch.sh DESTINATION ${CMAKE_INSTALL_BINDIR} RENAME sandpile-pvbatch)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/sandpile/scenes
        FILES_MATCHING PATTERN "*.json")
install(FILES ${PROJECT_SOURCE_DIR}/resources/paraview/open_run.py DESTINATION ${CMAKE_INSTALL_DATADIR}/sandpile/paraview)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/CHANGELOG.md DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/sandpile)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/sandpile/docs PATTERN "bench" EXCLUDE)

set(CPACK_PACKAGE_NAME sandpile)
set(CPACK_PACKAGE_VENDOR "Sandpile")
set(CPACK_PACKAGE_CONTACT "Sandpile developers <sandpile@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "DEM simulation of a sand pile poured from a funnel, with a Qt6 app and ParaView output")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_INSTALL_DIRECTORY sandpile)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# Not linked, but used: ParaView opens the run folders, xvfb-run serves
# sandpile-pvbatch without a display, llvmpipe runs the GPU backend without a GPU.
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "paraview, xvfb, xauth, libgl1-mesa-dri")
set(CPACK_GENERATOR DEB)
include(CPack)
