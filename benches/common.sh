# Sourced by the bench scripts (compare.sh, formats.sh, calibrate.sh, deterministic.sh): what
# they share.

# ensure_bin NAME BUILD BIN REPO: build bogieval (release) when BUILD is 1, then check that BIN
# runs; NAME is the script's name for the message.
ensure_bin() {
  local name="$1" build="$2" bin="$3" repo="$4"
  if [ "$build" = 1 ]; then
    printf '%s\n' "== cargo build --release" >&2
    (cd "$repo" && cargo build --release --bin bogieval) >&2
  fi
  [ -x "$bin" ] || { printf '%s\n' "$name: $bin missing (build it, or drop --no-build)" >&2; exit 2; }
}

# GNU time (for -v: peak RSS), installed with apt-get when missing.
ensure_gnu_time() {
  if ! /usr/bin/time -v true >/dev/null 2>&1; then
    printf '%s\n' "== installing GNU time" >&2
    (apt-get install -y time || { apt-get update && apt-get install -y time; }) >&2
  fi
}

# fixture_key BIN REPO: the cache key of campaigns that `BIN fixture` writes. It follows the
# code that writes them (fixture, model, writers, config) and the schedule, so a changed
# generator makes new files and a changed reader does not. With BOGIEVAL_BIN set, the repo's
# sources may not be the binary's: the key is then the binary's own.
fixture_key() {
  local bin="$1" repo="$2"
  printf 'bv-%s\n' "$( (if [ -n "${BOGIEVAL_BIN:-}" ]; then sha256sum "$bin"; else
    cd "$repo" && git ls-files -s crates/fixture crates/model crates/measure/src/segment/piece.rs crates/ingest/src/mcap/write.rs crates/ingest/src/csv/write.rs crates/core/src/config; fi
    cat "$repo/benches/peer/schedule.py"; "$bin" --version 2>/dev/null || true) | sha256sum | cut -c1-10)"
}
