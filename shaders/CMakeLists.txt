# GLSL compute and graphics shaders, compiled to SPIR-V by glslangValidator at build time and embedded
# as constexpr arrays (pose scoring: issue 5; renderer: issue 8). No shaders exist yet.
