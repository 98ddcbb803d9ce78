-- Granary schema version 6: where each attempt ran, and the latest checkpoint of each unfinished
-- job, so that a job stopped on one machine resumes on another (workers on a cluster).

-- The attempt's machine as its worker reported it: Slurm ids (NULL outside Slurm), the CPUs it
-- may use (SLURM_CPUS_PER_TASK, else its affinity mask) and the memory it may use in bytes (the
-- Slurm allocation, else the machine's). Values from the worker's environment: validated and
-- bounded by the server, NULL where the worker did not know.
ALTER TABLE attempts ADD COLUMN slurm_job_id INTEGER;
ALTER TABLE attempts ADD COLUMN slurm_array_job_id INTEGER;
ALTER TABLE attempts ADD COLUMN slurm_array_task_id INTEGER;
ALTER TABLE attempts ADD COLUMN cpus INTEGER;
ALTER TABLE attempts ADD COLUMN memory_bytes INTEGER;

-- The engine's checkpoint of a job as a --server worker uploaded it (POST /api/worker/checkpoint),
-- the latest one only; the worker that claims the job next downloads it and resumes from it.
-- Deleted when the job is done, failed for good or cancelled. bytes is the engine's checkpoint
-- file as written.
CREATE TABLE job_checkpoints (
    job_id      INTEGER PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    attempt_id  INTEGER NOT NULL REFERENCES attempts (id),
    sha256      TEXT NOT NULL,
    size_bytes  INTEGER NOT NULL,
    bytes       BLOB NOT NULL,
    stored_at   REAL NOT NULL
);
