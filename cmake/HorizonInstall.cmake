# Install layout and the data the horizon executable finds beside itself
# (docs/building.md). Included by src/CMakeLists.txt once the `horizon` target
# exists.
#
#   <prefix>/bin/horizon
#   <prefix>/share/horizon/plot/plot_*.py          run by `experiment ... --plot`
#   <prefix>/share/horizon/examples/*.toml         the example configs of tools/
#   <prefix>/lib/systemd/system/horizon.service    ExecStart points at <prefix>/bin/horizon
#   <prefix>/lib/udev/rules.d/99-horizon.rules
#   <prefix>/share/doc/horizon/README.md
#
# The executable looks for its data at <its directory>/HORIZON_DATA_RELDIR
# (../share/horizon by default), so an installed or extracted tree works from
# anywhere. The build tree mirrors that: the data is staged in
# <build>/share/horizon next to <build>/horizon, which looks at
# <its directory>/share/horizon as its second place.

set(HORIZON_INSTALL_SYSTEMDDIR "lib/systemd/system" CACHE STRING
    "systemd unit directory, relative to the install prefix (or absolute)")
set(HORIZON_INSTALL_UDEVDIR "lib/udev/rules.d" CACHE STRING
    "udev rules directory, relative to the install prefix (or absolute)")
set(HORIZON_INSTALL_DATADIR "${CMAKE_INSTALL_DATADIR}/horizon")

# Relative path from the executable's directory to the data directory, fixed at
# configure time so that `cmake --install --prefix P` can move the whole tree.
file(RELATIVE_PATH HORIZON_DATA_RELDIR "/root/${CMAKE_INSTALL_BINDIR}" "/root/${HORIZON_INSTALL_DATADIR}")
if(IS_ABSOLUTE "${CMAKE_INSTALL_BINDIR}" OR IS_ABSOLUTE "${CMAKE_INSTALL_DATADIR}")
  file(RELATIVE_PATH HORIZON_DATA_RELDIR "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_DATADIR}/horizon")
endif()
target_compile_definitions(horizon PRIVATE
  HORIZON_DATA_RELDIR="${HORIZON_DATA_RELDIR}"
  HORIZON_VERSION="${PROJECT_VERSION}")

# Stage the plot scripts into the build tree at build time (a dependency of the
# executable, so editing a script and rebuilding `horizon` refreshes the copy).
file(GLOB horizon_plot_scripts CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/plot_*.py)
set(horizon_staged)
foreach(script ${horizon_plot_scripts})
  get_filename_component(script_name ${script} NAME)
  set(staged ${PROJECT_BINARY_DIR}/share/horizon/plot/${script_name})
  add_custom_command(OUTPUT ${staged}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${script} ${staged}
                     DEPENDS ${script}
                     COMMENT "Staging ${script_name} in share/horizon/plot"
                     VERBATIM)
  list(APPEND horizon_staged ${staged})
endforeach()
add_custom_target(horizon_data DEPENDS ${horizon_staged})
add_dependencies(horizon horizon_data)

install(TARGETS horizon RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${horizon_plot_scripts} DESTINATION ${HORIZON_INSTALL_DATADIR}/plot)
file(GLOB horizon_example_configs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/*.toml)
install(FILES ${horizon_example_configs} DESTINATION ${HORIZON_INSTALL_DATADIR}/examples)
install(FILES ${PROJECT_SOURCE_DIR}/tools/99-horizon.rules DESTINATION ${HORIZON_INSTALL_UDEVDIR})
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

# The unit's ExecStart names the installed executable. The prefix is only known
# at install time (`cmake --install --prefix P`, or CPack's /usr), so the unit
# is written then, from tools/horizon.service, and installed like any file
# (DESTDIR and the install manifest apply).
install(CODE "
  set(horizon_unit_src \"${PROJECT_SOURCE_DIR}/tools/horizon.service\")
  set(horizon_unit_tmp \"${PROJECT_BINARY_DIR}/install-staging/horizon.service\")
  set(horizon_bindir \"${CMAKE_INSTALL_BINDIR}\")
  if(NOT IS_ABSOLUTE \"\${horizon_bindir}\")
    set(horizon_bindir \"\${CMAKE_INSTALL_PREFIX}/\${horizon_bindir}\")
  endif()
  file(READ \"\${horizon_unit_src}\" horizon_unit)
  string(REPLACE \"/usr/local/bin/horizon \" \"\${horizon_bindir}/horizon \" horizon_unit \"\${horizon_unit}\")
  file(WRITE \"\${horizon_unit_tmp}\" \"\${horizon_unit}\")
  set(horizon_unitdir \"${HORIZON_INSTALL_SYSTEMDDIR}\")
  if(NOT IS_ABSOLUTE \"\${horizon_unitdir}\")
    set(horizon_unitdir \"\${CMAKE_INSTALL_PREFIX}/\${horizon_unitdir}\")
  endif()
  file(INSTALL DESTINATION \"\${horizon_unitdir}\" TYPE FILE FILES \"\${horizon_unit_tmp}\")
")
