# CPack: a Debian package of the install tree (docs/building.md).
#
#   cmake --build build && (cd build && cpack -G DEB)
#
# gives horizon_<version>_<arch>.deb with everything `cmake --install` puts
# under /usr. Depends is computed by dpkg-shlibdeps from the executable's
# shared libraries; python3-matplotlib (plots) and python3-numpy (the Python
# module, docs/python.md) are only recommended.
set(CPACK_PACKAGE_NAME "horizon")
set(CPACK_PACKAGE_VENDOR "horizon")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "event-camera horizon tracking and low-latency roll control")
set(CPACK_PACKAGE_DESCRIPTION
    "horizon tracks a horizon line in the events of a DAVIS240C camera (sliding-window Hough transform, \
Kalman filter), closes a PD roll loop at 1 kHz and sends motor commands over UART to an STM32 flight \
controller. It includes the daemon, a simulator, readers and converters for event recordings, the \
experiments with their plot scripts, a systemd unit and a udev rule.")
set(HORIZON_PACKAGE_CONTACT "horizon maintainers <horizon@localhost>" CACHE STRING "Maintainer field of the .deb")
set(CPACK_PACKAGE_CONTACT "${HORIZON_PACKAGE_CONTACT}")
set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGING_INSTALL_PREFIX "/usr")
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME "DEB-DEFAULT")
set(CPACK_DEBIAN_PACKAGE_SECTION "science")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3, python3-matplotlib, python3-numpy")
set(CPACK_DEBIAN_COMPRESSION_TYPE "gzip")
include(CPack)
