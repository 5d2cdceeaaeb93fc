# Seeds of each fuzz target, sourced by run_fuzzer.sh and update_corpus.sh:
# the project's own files of that kind, copied into one folder.
# copySeeds NAME ROOT DIR: fills DIR (made empty first) with NAME's seed files.
copySeeds() {
  rm -rf "$3"
  mkdir -p "$3"
  case "$1" in
    scene) cp "$2"/resources/scenes/*.json "$2"/tests/ui/scenes/small_funnel.json "$3"/
           cp "$2"/tests/paraview/small_funnel.json "$3"/paraview_small_funnel.json ;;
    energy_csv) cp "$2"/fuzz/seeds/energy_csv/* "$3"/ ;;  # shaped like the files of a real run
  esac
}
