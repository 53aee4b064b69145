# Build information for `dqpose --version`: the project version and the git commit, taken at
# configure time (CMake configures again by itself when HEAD moves, so the hash follows commits;
# "-dirty" says the tree had uncommitted changes to tracked files when it was configured).
# A source tarball has no git: pass -DDQPOSE_GIT_HASH=... or get "unknown (no git checkout)".
#
# Writes ${PROJECT_BINARY_DIR}/generated/dqpose_build_info.h (rewritten only when its content
# changes, so a configure run rebuilds nothing else) and sets DQPOSE_GENERATED_INCLUDE_DIR.
set(DQPOSE_GIT_HASH "" CACHE STRING "Commit to report in dqpose --version (default: asked from git at configure time)")

# Re-run the configure step when the git file `name` (HEAD, refs/heads/...) changes.
function(_dqpose_watch_git_path name)
  execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} rev-parse --path-format=absolute --git-path ${name}
                  OUTPUT_VARIABLE _file OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(_file AND EXISTS "${_file}")
    set_property(DIRECTORY ${PROJECT_SOURCE_DIR} APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_file}")
  endif()
endfunction()

set(_dqpose_git_hash "${DQPOSE_GIT_HASH}")
if(NOT _dqpose_git_hash)
  find_package(Git QUIET)
  if(GIT_FOUND)
    # Only the project's own checkout counts (not a git repository a tarball was unpacked in).
    execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} rev-parse --show-toplevel
                    OUTPUT_VARIABLE _dqpose_git_top OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} rev-parse --short=12 HEAD
                    OUTPUT_VARIABLE _dqpose_git_hash OUTPUT_STRIP_TRAILING_WHITESPACE
                    RESULT_VARIABLE _dqpose_git_result ERROR_QUIET)
    file(REAL_PATH "${PROJECT_SOURCE_DIR}" _dqpose_source_real)
    if(_dqpose_git_top)
      file(REAL_PATH "${_dqpose_git_top}" _dqpose_git_top)
    endif()
    if(_dqpose_git_result EQUAL 0 AND _dqpose_git_hash AND _dqpose_git_top STREQUAL _dqpose_source_real)
      execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} status --porcelain --untracked-files=no
                      OUTPUT_VARIABLE _dqpose_git_changes OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
      if(_dqpose_git_changes)
        string(APPEND _dqpose_git_hash "-dirty")
      endif()
      # Configure again when HEAD or the branch it points to moves.
      _dqpose_watch_git_path(HEAD)
      execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} symbolic-ref -q HEAD
                      OUTPUT_VARIABLE _dqpose_branch OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
      if(_dqpose_branch)
        _dqpose_watch_git_path(${_dqpose_branch})
      endif()
    else()
      set(_dqpose_git_hash "")
    endif()
  endif()
endif()
if(NOT _dqpose_git_hash)
  set(_dqpose_git_hash "unknown (no git checkout)")
endif()

set(DQPOSE_GENERATED_INCLUDE_DIR ${PROJECT_BINARY_DIR}/generated)
configure_file(${CMAKE_CURRENT_LIST_DIR}/dqpose_build_info.h.in ${DQPOSE_GENERATED_INCLUDE_DIR}/dqpose_build_info.h @ONLY)
