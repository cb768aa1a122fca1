# Install layout and CPack configuration: a Debian package and a .tar.gz holding relume-cli and,
# when the studio is built (RELUME_BUILD_UI and the relume target), relume with its desktop
# entry, icon, MIME type for .relume bundles and AppStream metainfo.
#
#   cmake --build build && cd build && cpack -G DEB     # relume_<version>_<arch>.deb
#   cpack -G TGZ                                        # relume-<version>-Linux.tar.gz
#
# The programs link relume_core statically; the package depends on the shared libraries they use
# (OpenImageIO, Qt 6, libstdc++), found by dpkg-shlibdeps when it is installed.
include(GNUInstallDirs)

set(RELUME_PACKAGING_DIR ${CMAKE_CURRENT_LIST_DIR})
set(RELUME_PACKAGE_MAINTAINER "Relume maintainers <maintainers@relume.invalid>"
    CACHE STRING "Maintainer field of the Debian package")

# The studio's own install rules (app/studio, ui/) put relume, relume.desktop and the scalable
# icon in place; here go the files that only packaging needs.
set(RELUME_PACKAGE_HAS_STUDIO OFF)
if(RELUME_BUILD_UI AND TARGET relume)
  set(RELUME_PACKAGE_HAS_STUDIO ON)
endif()

# MIME type for .relume bundles (glob and magic), so file managers know them and a double-click
# opens the studio. Installed with the CLI too: the type describes the file, not the program.
install(FILES ${RELUME_PACKAGING_DIR}/linux/relume-mime.xml
        DESTINATION ${CMAKE_INSTALL_DATADIR}/mime/packages RENAME relume.xml)
if(EXISTS ${PROJECT_SOURCE_DIR}/resources/icons/relume.svg)
  install(FILES ${PROJECT_SOURCE_DIR}/resources/icons/relume.svg
          DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/mimetypes
          RENAME application-x-relume-bundle.svg)
endif()
if(RELUME_PACKAGE_HAS_STUDIO)
  # AppStream metainfo; bump the date with each release (kept fixed so builds are reproducible).
  set(RELUME_RELEASE_DATE 2026-12-13)
  configure_file(${RELUME_PACKAGING_DIR}/linux/relume.metainfo.xml.in
                 ${CMAKE_CURRENT_BINARY_DIR}/relume.metainfo.xml @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/relume.metainfo.xml
          DESTINATION ${CMAKE_INSTALL_DATADIR}/metainfo)
endif()

# Man pages, compressed as Debian policy asks (gzip -n: no timestamp, so the package is
# reproducible).
find_program(RELUME_GZIP gzip)
set(RELUME_MAN_PAGES relume-cli.1)
if(RELUME_PACKAGE_HAS_STUDIO)
  list(APPEND RELUME_MAN_PAGES relume.1)
endif()
foreach(page IN LISTS RELUME_MAN_PAGES)
  set(src ${RELUME_PACKAGING_DIR}/man/${page})
  if(RELUME_GZIP)
    set(plain ${CMAKE_CURRENT_BINARY_DIR}/man/${page})
    set(out ${plain}.gz)
    add_custom_command(OUTPUT ${out}
                       COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/man
                       COMMAND ${CMAKE_COMMAND} -E copy ${src} ${plain}
                       COMMAND ${RELUME_GZIP} -9nf ${plain}
                       DEPENDS ${src} VERBATIM)
    list(APPEND RELUME_MAN_OUTPUTS ${out})
    install(FILES ${out} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
  else()
    install(FILES ${src} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
  endif()
endforeach()
if(RELUME_MAN_OUTPUTS)
  add_custom_target(relume_man_pages ALL DEPENDS ${RELUME_MAN_OUTPUTS})
endif()
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/relume)

# ---- CPack ----
set(CPACK_PACKAGE_NAME relume)
set(CPACK_PACKAGE_VENDOR "Relume")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_DESCRIPTION
    "Relume compresses image-based relighting data (one view under many directional lights)\n\
with block-wise PCA: eigenimages coded with an 8x8 DCT, Lloyd-Max quantisers and\n\
arithmetic coding, relighting coefficients uniformly quantised and arithmetic coded.\n\
It relights straight from the compressed .relume bundle.\n\
.\n\
relume-cli encodes, decodes, relights, inspects and evaluates bundles from the\n\
command line.")
if(RELUME_PACKAGE_HAS_STUDIO)
  string(APPEND CPACK_PACKAGE_DESCRIPTION
         " relume is the desktop studio: it shows the cost and the error\nof each setting while you tune it.")
endif()
set(CPACK_PACKAGE_CONTACT "${RELUME_PACKAGE_MAINTAINER}")
set(CPACK_PACKAGE_INSTALL_DIRECTORY relume)
set(CPACK_RESOURCE_FILE_README ${PROJECT_SOURCE_DIR}/README.md)
set(CPACK_STRIP_FILES ON)
set(CPACK_GENERATOR DEB TGZ)
set(CPACK_SOURCE_GENERATOR TGZ)
set(CPACK_SOURCE_IGNORE_FILES "/\\\\.git/" "/build[^/]*/" "/out/")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)

set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${RELUME_PACKAGE_MAINTAINER}")
# Runtime dependencies: dpkg-shlibdeps reads them off the binaries when it is present
# (package dpkg-dev); otherwise the Debian 12 names are given by hand.
find_program(RELUME_DPKG_SHLIBDEPS dpkg-shlibdeps)
if(RELUME_DPKG_SHLIBDEPS)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
else()
  set(deps "libopenimageio2.4, libstdc++6 (>= 12), libc6 (>= 2.34), libgcc-s1")
  if(RELUME_PACKAGE_HAS_STUDIO)
    string(APPEND deps ", libqt6core6 (>= 6.4), libqt6gui6 (>= 6.4), libqt6widgets6 (>= 6.4)"
                       ", libqt6opengl6 (>= 6.4), libqt6openglwidgets6 (>= 6.4), libgl1")
  endif()
  set(CPACK_DEBIAN_PACKAGE_DEPENDS "${deps}")
endif()
if(RELUME_PACKAGE_HAS_STUDIO)
  # The studio draws through Qt's xcb or wayland plugin and OpenGL; the icon and MIME caches are
  # refreshed by the dpkg triggers of these packages.
  set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "qt6-wayland, libgl1-mesa-dri, shared-mime-info, hicolor-icon-theme, desktop-file-utils")
else()
  set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "shared-mime-info")
endif()

include(CPack)
