# RLC_SOURCE_COMMIT, the commit the build records in common/version.h (kSourceCommit): git's HEAD
# at configure time, and CMake configures again whenever HEAD moves (a commit, a checkout), so the
# record stays current. Without git or a checkout (a tarball, the Docker context, which has no
# .git) the RLC_SOURCE_COMMIT environment variable (the Dockerfile's build argument), else
# "unknown". Local changes not yet committed are not recorded.
set(RLC_SOURCE_COMMIT "unknown")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS "${PROJECT_SOURCE_DIR}/.git")
  execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${PROJECT_SOURCE_DIR}" rev-parse HEAD --absolute-git-dir
                  OUTPUT_VARIABLE git_out OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE git_failed ERROR_QUIET)
  if(NOT git_failed)
    string(REPLACE "\n" ";" git_out "${git_out}")
    list(GET git_out 0 RLC_SOURCE_COMMIT)
    list(GET git_out 1 git_dir)
    # HEAD's log grows with every commit and checkout in this checkout (a worktree has its own).
    foreach(moved "${git_dir}/HEAD" "${git_dir}/logs/HEAD")
      if(EXISTS "${moved}")
        set_property(DIRECTORY "${PROJECT_SOURCE_DIR}" APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${moved}")
      endif()
    endforeach()
  endif()
elseif(NOT "$ENV{RLC_SOURCE_COMMIT}" STREQUAL "")
  set(RLC_SOURCE_COMMIT "$ENV{RLC_SOURCE_COMMIT}")
endif()
string(REGEX REPLACE "[^0-9A-Za-z._-]" "_" RLC_SOURCE_COMMIT "${RLC_SOURCE_COMMIT}")
