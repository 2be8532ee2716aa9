# Every shaders/*.{comp,vert,frag} is compiled by glslangValidator at build time (errors fail the build)
# and embedded as `inline constexpr std::uint32_t k<Name>Spv[]` in <build>/generated/shaders/<file>.spv.h,
# e.g. shaders/score_poses.comp -> #include "shaders/score_poses.comp.spv.h", array kScorePosesCompSpv.
# Host and GLSL share the headers in shaders/shared/ (bindings, workgroup sizes, structs; written as
# shaders/shared/glsl_shim.h describes), included by GLSL with -I shaders/shared; every shader is
# recompiled when any of them changes.
# The binary never loads SPIR-V from a path at run time.
file(GLOB shader_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.comp ${CMAKE_CURRENT_SOURCE_DIR}/*.vert ${CMAKE_CURRENT_SOURCE_DIR}/*.frag)
file(GLOB shader_headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shared/*.h)
set(gen_dir ${CMAKE_BINARY_DIR}/generated/shaders)
file(MAKE_DIRECTORY ${gen_dir})
set(outputs)
foreach(src ${shader_sources})
  get_filename_component(file ${src} NAME)
  set(spv ${gen_dir}/${file}.spv)
  set(hdr ${gen_dir}/${file}.spv.h)
  add_custom_command(
    OUTPUT ${hdr}
    COMMAND Vulkan::glslangValidator -V --target-env vulkan1.1 -I${CMAKE_CURRENT_SOURCE_DIR}/shared
            -o ${spv} ${src}
    COMMAND ${CMAKE_COMMAND} -DSPV=${spv} -DHEADER=${hdr} -DNAME=${file} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_spirv.cmake
    DEPENDS ${src} ${shader_headers} ${CMAKE_CURRENT_SOURCE_DIR}/embed_spirv.cmake
    COMMENT "glslang: ${file}"
    VERBATIM)
  list(APPEND outputs ${hdr})
endforeach()
add_custom_target(rescan_shader_headers DEPENDS ${outputs})
add_library(rescan_shaders INTERFACE)
target_include_directories(rescan_shaders INTERFACE ${CMAKE_BINARY_DIR}/generated ${PROJECT_SOURCE_DIR})
add_dependencies(rescan_shaders rescan_shader_headers)
