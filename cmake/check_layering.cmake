# Fails when a dependency points the wrong way: runtime/ may include only runtime/; fit/ only
# runtime/ and fit/; io/ also io/; convert/ also convert/; cli/ anything.
# Run at build time (target keyfit_layering): cmake -DROOT=<source dir> -P check_layering.cmake
set(bad "")
# Appends to `bad` each line of a file under ROOT/layer that includes a folder of `forbidden`.
function(check_layer layer forbidden)
  set(found "${bad}")
  file(GLOB_RECURSE sources "${ROOT}/${layer}/*.h" "${ROOT}/${layer}/*.cc")
  foreach(source ${sources})
    file(STRINGS "${source}" includes REGEX "^[ \t]*#[ \t]*include[ \t]*\"(${forbidden})/")
    foreach(line ${includes})
      file(RELATIVE_PATH rel "${ROOT}" "${source}")
      string(APPEND found "  ${rel}: ${line}\n")
    endforeach()
  endforeach()
  set(bad "${found}" PARENT_SCOPE)
endfunction()
check_layer(runtime "fit|io|convert|cli")
check_layer(fit "io|convert|cli")
check_layer(io "convert|cli")
check_layer(convert "cli")
if(bad)
  message(FATAL_ERROR
    "keyfit layering: runtime/ includes only runtime/, fit/ no io/, convert/ or cli/, io/ no convert/ or cli/, convert/ no cli/:\n${bad}")
endif()
