# Install rules and the exported CMake package (btfkitConfig.cmake, btfkitTargets.cmake), plus
# a pkg-config file. Headers install under include/btfkit/<folder>/: a consumer includes
# <btfkit/rig/planner.h>; the headers' own includes ("core/direction.h") resolve through
# include/btfkit, which the targets also export.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Library targets in link order (dependents first), as btf_<name> -> btfkit::<name>.
set(BTF_LIBRARIES pipeline capture fitting acquisition dataset simulator rig core)
set(BTF_HEADER_FOLDERS core rig simulator dataset acquisition fitting pipeline)
set(BTF_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/btfkit)

foreach(name IN LISTS BTF_LIBRARIES)
  set_target_properties(btf_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(btf_${name} INTERFACE
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/btfkit>)
  add_library(btfkit::${name} ALIAS btf_${name})
  list(APPEND BTF_EXPORTED btf_${name})
  list(APPEND BTF_PC_LIBS -lbtf_${name})
endforeach()
list(JOIN BTF_PC_LIBS " " BTF_PC_LIBS)

install(TARGETS ${BTF_EXPORTED} btf EXPORT btfkitTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(folder IN LISTS BTF_HEADER_FOLDERS)
  install(DIRECTORY ${folder}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/btfkit/${folder}
    FILES_MATCHING PATTERN "*.h"
    PATTERN "test_support.h" EXCLUDE
    PATTERN "grbl_test_rig.h" EXCLUDE
    PATTERN "*_test*.h" EXCLUDE)
endforeach()

install(EXPORT btfkitTargets NAMESPACE btfkit:: DESTINATION ${BTF_CMAKE_DIR})
configure_package_config_file(cmake/btfkitConfig.cmake.in
  ${PROJECT_BINARY_DIR}/btfkitConfig.cmake INSTALL_DESTINATION ${BTF_CMAKE_DIR})
# 0.x: minor versions may break the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/btfkitConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/btfkitConfig.cmake
              ${PROJECT_BINARY_DIR}/btfkitConfigVersion.cmake
        DESTINATION ${BTF_CMAKE_DIR})

# The .pc file finds its prefix from where it lies (${pcfiledir}), so the prefix may move.
file(RELATIVE_PATH BTF_PC_PREFIX /p/${CMAKE_INSTALL_LIBDIR}/pkgconfig /p)
configure_file(cmake/btfkit.pc.in ${PROJECT_BINARY_DIR}/btfkit.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/btfkit.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# The Python module (python/) and its type stub, into the prefix's site-packages.
if(TARGET btfkit_python)
  install(TARGETS btfkit_python LIBRARY DESTINATION ${BTF_PYTHON_INSTALL_DIR})
  install(FILES python/btfkit.pyi DESTINATION ${BTF_PYTHON_INSTALL_DIR})
endif()
