-- Granary schema version 7: the runs a later diagnosis reuses instead of running them again.

-- A run is defined by its case (the whole job input, seed included: jobs.case_json) and the
-- engine build that ran it (silo::engine_build_identity: the project version and a digest of
-- the physics sources and build flags). The orchestrator enters each diagnosis run it collects
-- that a worker of its own build finished; a later diagnosis that needs the same case under the
-- same identity takes the stored result and queues nothing. key_sha256 (SHA-256 of engine_build,
-- a newline and case_json) only finds the row: a lookup compares engine_build and case_json in
-- full, so a digest collision can never hand back another run's result. The result itself is
-- the job's, as stored by the attempt named here (results.attempt_id, unique): should the job's
-- result ever be replaced, the entry no longer matches and the run is made again.
CREATE TABLE run_cache (
    key_sha256   TEXT PRIMARY KEY,
    engine_build TEXT NOT NULL,
    case_json    TEXT NOT NULL,
    job_id       INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    attempt_id   INTEGER NOT NULL REFERENCES attempts (id) ON DELETE CASCADE,
    created_at   REAL NOT NULL
);
CREATE INDEX run_cache_by_job ON run_cache (job_id);
