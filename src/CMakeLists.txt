foreach(stage IN LISTS LIPMOTION_STAGES)
  add_subdirectory(${stage})
endforeach()
