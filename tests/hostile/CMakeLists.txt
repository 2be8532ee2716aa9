# The hostile-input corpus (tests/hostile/corpus.py, docs/cli.md "Hostile input"): generated at test time,
# each case run through the `rescan` executable, its exit code and the first words of its message checked.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME HostileCorpus
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/corpus.py check --rescan $<TARGET_FILE:rescan>
                 --work ${CMAKE_CURRENT_BINARY_DIR}/corpus)
set_tests_properties(HostileCorpus PROPERTIES TIMEOUT 1800)
