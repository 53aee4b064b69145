# Explicit source lists (issue 14 item 6) instead of file(GLOB), which silently builds whatever
# lies in a folder and nothing in its subfolders. The reverse slip, a new file left out of its
# list, is caught here at configure time:
#   dqpose_check_source_list(PATTERN FILE...)
# fails when a file of the calling folder matching PATTERN (e.g. "*.cpp") is not among FILE...
# (names relative to the folder, or absolute).
function(dqpose_check_source_list pattern)
  set(_listed)
  foreach(_f IN LISTS ARGN)
    get_filename_component(_abs "${_f}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
    list(APPEND _listed "${_abs}")
  endforeach()
  file(GLOB _present "${CMAKE_CURRENT_SOURCE_DIR}/${pattern}")
  foreach(_f IN LISTS _present)
    if(NOT _f IN_LIST _listed)
      file(RELATIVE_PATH _rel "${PROJECT_SOURCE_DIR}" "${_f}")
      file(RELATIVE_PATH _lists "${PROJECT_SOURCE_DIR}" "${CMAKE_CURRENT_LIST_FILE}")
      message(FATAL_ERROR "${_rel} is in no source list: add it to ${_lists}")
    endif()
  endforeach()
endfunction()
