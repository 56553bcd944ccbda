# Sourced by the bench scripts (compare.sh, formats.sh): what they share.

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
    cd "$repo" && git ls-files -s src/fixture src/model src/ingest/mcap/write.rs src/ingest/csv/write.rs src/config; fi
    cat "$repo/benches/peer/schedule.py"; "$bin" --version 2>/dev/null || true) | sha256sum | cut -c1-10)"
}
