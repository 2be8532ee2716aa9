rescan_library(rescan_io
  SOURCES ply_header.cpp ply_text.cpp ply_layout.cpp ply_vertex.cpp ply_faces.cpp ply_read.cpp ply_write.cpp
  DEPS rescan_core)
