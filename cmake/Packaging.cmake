# Installation and the Debian package trajlib_<version>_amd64.deb (deploy/package runs
# `cpack -G DEB` in its build folder). What goes where:
#   /usr/bin/                         trajlib-server, trajlib, trajlib-maze, trajlib-dog
#   /etc/trajlib/                     loopback.xml, lan.xml, secure.xml (Cyclone DDS profiles; conffiles)
#   /etc/default/trajlib-server       the unit's settings: profile, domain, extra options (conffile)
#   /lib/systemd/system/              trajlib-server.service
#   /usr/share/trajlib/               make-certs (the DDS Security PKI), mazes/ (board layouts),
#                                     dog-demos/ (joystick scripts)
#   /usr/share/doc/trajlib/           README.md, security.md
# The maintainer scripts (deploy/debian/) create the system user `trajlib` and /var/lib/trajlib,
# enable and start the unit, stop it on removal, and remove user and store on purge only.
# The experiment programs (exp-*) are not shipped: they reproduce the thesis's figures from a
# source tree and are built there.
include(GNUInstallDirs)

install(TARGETS trajlib-server trajlib trajlib-maze trajlib-dog
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES deploy/cyclonedds-loopback.xml DESTINATION /etc/trajlib RENAME loopback.xml)
install(FILES deploy/cyclonedds-lan.xml DESTINATION /etc/trajlib RENAME lan.xml)
install(FILES deploy/cyclonedds-secure.xml DESTINATION /etc/trajlib RENAME secure.xml)
install(FILES deploy/trajlib-server.default DESTINATION /etc/default RENAME trajlib-server)
install(FILES deploy/trajlib-server.service DESTINATION /lib/systemd/system)
install(PROGRAMS deploy/security/make-certs DESTINATION ${CMAKE_INSTALL_DATADIR}/trajlib)
install(DIRECTORY drivers/maze/data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/trajlib/mazes
        FILES_MATCHING PATTERN "*.json")
install(DIRECTORY clients/dog/demos/ DESTINATION ${CMAKE_INSTALL_DATADIR}/trajlib/dog-demos
        FILES_MATCHING PATTERN "*.json")
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES deploy/security/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME security.md)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME trajlib)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "trajlib developers <trajlib@localhost>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "library server for robot behaviours over DDS")
set(CPACK_PACKAGE_DESCRIPTION
    "trajlib keeps libraries of stored trajectories in a SQLite store and turns them into \
policies that robots query over Cyclone DDS: trajlib-server (a systemd unit), the trajlib \
command line, and the marble maze and LittleDog robot clients.")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # trajlib_<version>_amd64.deb
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
# The shared libraries' packages (libddsc0debian, libsqlite3-0, libmujoco, libompl, libpcl-*,
# ...) come from dpkg-shlibdeps; these are the rest: adduser for the postinst, OpenSSL for
# make-certs.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "openssl, cyclonedds-tools")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/deploy/debian/conffiles ${PROJECT_SOURCE_DIR}/deploy/debian/postinst
    ${PROJECT_SOURCE_DIR}/deploy/debian/prerm ${PROJECT_SOURCE_DIR}/deploy/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
