rescan_library(rescan_io SOURCES ply.cpp ply_write.cpp DEPS rescan_core)
