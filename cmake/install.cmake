# SPDX-License-Identifier: MIT
# Installation in the FHS places (GNUInstallDirs) and the Debian package (CPack DEB):
#   bin/           winnow-run, winnowd, winnow
#   /etc/winnow/   winnowd.json and the Cyclone DDS configurations (conffiles)
#   lib/systemd/system/winnowd.service, lib/sysusers.d/winnow.conf (the `winnow` user)
#   share/man/man1 the three programs' man pages (help2man, from their --help)
#   share/bash-completion/completions/winnow (from `winnow completion bash`)
#   share/doc/winnow/ README, the field reference and schema, the examples
# The release preset installs under /usr (a package's prefix; CMAKE_INSTALL_PREFIX overrides it):
#   cmake --install build/release                     # or: cmake --install build/release --prefix /opt/winnow
#   cpack --config build/release/CPackConfig.cmake    # winnow_<version>_<arch>.deb
# tests/package/test_deb.sh builds the .deb, unpacks it in a scratch root and runs what it installs.
include(GNUInstallDirs)

# The configuration folder: /etc/winnow under /usr (GNUInstallDirs maps /usr's etc to /etc), else
# <prefix>/etc/winnow.
set(WINNOW_CONFIG_DIR "${CMAKE_INSTALL_FULL_SYSCONFDIR}/winnow")

install(TARGETS winnow-run RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES README.md docs/fields.md docs/experiment.schema.json DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples
        PATTERN "__pycache__" EXCLUDE)

set(_winnow_programs winnow-run)
if(WINNOW_BUILD_SERVICE)
  list(APPEND _winnow_programs winnowd winnow_cli)
  install(FILES deploy/winnowd.json deploy/cyclonedds-lan.xml deploy/cyclonedds-unicast.xml
                deploy/cyclonedds-loopback.xml
          DESTINATION ${WINNOW_CONFIG_DIR})
  configure_file(deploy/winnowd.service.in ${PROJECT_BINARY_DIR}/deploy/winnowd.service @ONLY)
  # /lib/systemd/system under /usr (Debian's systemd unit folder; merged /usr makes it /usr/lib too).
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(_winnow_unit_dir /lib/systemd/system)
  else()
    set(_winnow_unit_dir ${CMAKE_INSTALL_LIBDIR}/systemd/system)
  endif()
  install(FILES ${PROJECT_BINARY_DIR}/deploy/winnowd.service DESTINATION ${_winnow_unit_dir})
  install(FILES deploy/winnow.sysusers DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/sysusers.d RENAME winnow.conf)
  # The test PKI for DDS Security (README "Security"); it needs openssl.
  install(PROGRAMS deploy/security/make-identities.sh DESTINATION ${CMAKE_INSTALL_DATADIR}/winnow/security)
endif()

# Bash completion of winnow, from its own command line (`winnow completion bash`).
if(WINNOW_BUILD_SERVICE)
  set(_winnow_completion ${PROJECT_BINARY_DIR}/completion/winnow)
  add_custom_command(OUTPUT ${_winnow_completion}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/completion
    COMMAND sh -c "$0 completion bash > $1" $<TARGET_FILE:winnow_cli> ${_winnow_completion}
    DEPENDS winnow_cli
    COMMENT "bash completion of winnow"
    VERBATIM)
  add_custom_target(winnow_completion ALL DEPENDS ${_winnow_completion})
  install(FILES ${_winnow_completion} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)
endif()

# Man pages from the programs' own --help and --version (help2man), when help2man is installed.
find_program(HELP2MAN help2man)
if(HELP2MAN)
  set(_winnow_man_pages)
  foreach(target ${_winnow_programs})
    set(name $<TARGET_FILE_NAME:${target}>)
    set(page ${PROJECT_BINARY_DIR}/man/${target}.1.gz)
    # C.UTF-8: the help texts are UTF-8; gzip -n: Debian's compressed, reproducible pages.
    add_custom_command(OUTPUT ${page}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/man
      COMMAND ${CMAKE_COMMAND} -E env LC_ALL=C.UTF-8 ${HELP2MAN} --no-info --no-discard-stderr --section 1
              --name "${PROJECT_DESCRIPTION}" --output ${PROJECT_BINARY_DIR}/man/${target}.1 $<TARGET_FILE:${target}>
      COMMAND gzip -9nf ${PROJECT_BINARY_DIR}/man/${target}.1
      DEPENDS ${target}
      COMMENT "man page of ${target}"
      VERBATIM)
    list(APPEND _winnow_man_pages ${page})
  endforeach()
  add_custom_target(winnow_man_pages ALL DEPENDS ${_winnow_man_pages})
  # winnow_cli's file is `winnow`: its page is winnow.1.
  foreach(page ${_winnow_man_pages})
    get_filename_component(stem ${page} NAME_WE)
    if(stem STREQUAL "winnow_cli")
      set(stem winnow)
    endif()
    install(FILES ${page} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 RENAME ${stem}.1.gz)
  endforeach()
else()
  message(STATUS "help2man not found: no man pages (apt-get install help2man)")
endif()

# The Debian package.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME winnow)
set(CPACK_PACKAGE_VENDOR "winnow")
set(CPACK_PACKAGE_CONTACT "winnow maintainers <winnow@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_DESCRIPTION "winnow simulates the separation of threshed grain from straw with the discrete element \
method (kernels as spheres, straw as bendable segment chains) and serves the experiment as jobs \
over Cyclone DDS: winnowd (the server), winnow (the client) and winnow-run (the engine alone).")
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # Depends: from the libraries the programs link (dpkg-shlibdeps)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
if(WINNOW_BUILD_SERVICE)
  file(WRITE ${PROJECT_BINARY_DIR}/deploy/conffiles
       "${WINNOW_CONFIG_DIR}/winnowd.json\n${WINNOW_CONFIG_DIR}/cyclonedds-lan.xml\n"
       "${WINNOW_CONFIG_DIR}/cyclonedds-unicast.xml\n${WINNOW_CONFIG_DIR}/cyclonedds-loopback.xml\n")
  set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA "${PROJECT_SOURCE_DIR}/deploy/debian/postinst;${PROJECT_BINARY_DIR}/deploy/conffiles")
  set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
endif()
include(CPack)
