-- Granary schema version 5: a job's ParaView series (run.vtk_interval_s > 0), kept with its
-- result. One row per job, from the attempt that completed it (a later attempt's replaces it).
-- bytes is an uncompressed ustar archive (CASE_rN/run.pvd, walls.vtp, particles_NNNNN.vtp);
-- NULL when the series was larger than the server's max_vtk_bytes, and refusal says so, with
-- size_bytes the size it had. Nothing deletes these rows: like results they are never lost.
CREATE TABLE job_vtk (
    job_id      INTEGER PRIMARY KEY REFERENCES jobs (id),
    attempt_id  INTEGER NOT NULL REFERENCES attempts (id),
    sha256      TEXT NOT NULL,
    size_bytes  INTEGER NOT NULL,
    snapshots   INTEGER NOT NULL,
    bytes       BLOB,
    refusal     TEXT,
    stored_at   REAL NOT NULL,
    CHECK ((bytes IS NULL) <> (refusal IS NULL))
);
