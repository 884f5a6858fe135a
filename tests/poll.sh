# Waiting in the CLI tests for what a run has done, never for a fixed time,
# so that they hold whatever the solver's speed. Sourced by tests/cli_*.sh.
# until_seen CONDITION...: runs CONDITION every 20 ms until it holds, 60 s at most.
until_seen() { for _ in $(seq 3000); do "$@" && return 0; sleep 0.02; done; return 1; }
# lines_over N GLOB: the files matching GLOB (matched at each call, as they may
# not exist yet) hold more than N lines.
lines_over() {
  local files; files=$(compgen -G "$2") || return 1
  [ "$(cat $files | wc -l)" -gt "$1" ]  # unquoted: one word per file (mktemp paths)
}
