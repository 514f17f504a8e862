# Sourced by the MPI tests (tests/mpi/*_test.sh), after they set the array `mpi` (the launcher's
# command line, e.g. mpirun --allow-run-as-root --oversubscribe -np 3).
fail() { echo "FAIL: $*" >&2; exit 1; }

# run_with_dying_rank LOG COMMAND...: COMMAND under "${mpi[@]}" with SPRAWL_MPI_TEST_DIE_AFTER=1
# (rank 1 SIGKILLs itself when handed its second run, mpi/pool.h), output to LOG. Fails the test
# when the job exits 0; sets `rc` to mpirun's exit status.
run_with_dying_rank() {
  local log=$1
  shift
  set +e
  "${mpi[@]}" -x SPRAWL_MPI_TEST_DIE_AFTER=1 "$@" > "$log" 2>&1
  rc=$?
  set -e
  [ "$rc" -ne 0 ] || { cat "$log"; fail "the job with a dying rank exited 0"; }
}
