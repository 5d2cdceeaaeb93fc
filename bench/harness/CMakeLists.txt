# The harness behind `sandpile bench`: the speed-against-error sweep and the
# peer runs (LIGGGHTS and LAMMPS decks in bench/peers/). Added by app/ (it
# runs scenes through sandpile_run_command); the command itself stays thin in
# app/main.cpp.
add_library(sandpile_bench_command STATIC bench_command.cpp bench_peers.cpp bench_peers_dense.cpp dense_pile.cpp)
target_compile_options(sandpile_bench_command PRIVATE ${SANDPILE_WARNINGS})
target_compile_definitions(sandpile_bench_command PRIVATE SANDPILE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(sandpile_bench_command PUBLIC sandpile_run_command sandpile_analysis sandpile_plot)
