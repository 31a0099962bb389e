# Debian's mujocoConfig lists /usr/include/libqhull_r/, which the -dev package does not install: keep
# only the include folders of mujoco::mujoco that exist, or CMake refuses the imported target. Included
# by the top-level CMakeLists.txt and by the installed mracConfig.cmake (the same fix for a consumer).
if(TARGET mujoco::mujoco)
  get_target_property(_mrac_mj_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  set(_mrac_mj_inc_ok "")
  foreach(_dir IN LISTS _mrac_mj_inc)
    if(EXISTS "${_dir}")
      list(APPEND _mrac_mj_inc_ok "${_dir}")
    endif()
  endforeach()
  set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mrac_mj_inc_ok}")
  unset(_mrac_mj_inc)
  unset(_mrac_mj_inc_ok)
endif()
