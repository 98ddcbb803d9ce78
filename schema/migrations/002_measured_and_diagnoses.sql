-- Granary schema version 2: measured data versions, diagnoses, and diagnosis runs in the job queue.

-- Every upload is kept; the one with the highest version is the study's current data.
ALTER TABLE measured_datasets ADD COLUMN version INTEGER NOT NULL DEFAULT 1;
ALTER TABLE measured_datasets ADD COLUMN format TEXT NOT NULL DEFAULT 'json' CHECK (format IN ('csv', 'json'));
ALTER TABLE measured_datasets ADD COLUMN source_text TEXT NOT NULL DEFAULT '';   -- the body exactly as uploaded
ALTER TABLE measured_datasets ADD COLUMN source_sha256 TEXT NOT NULL DEFAULT '';
CREATE UNIQUE INDEX measured_versions ON measured_datasets (study_id, version);

-- A diagnosis of a study against one measured version (server/api/diagnosis_service.cpp). Its runs
-- are jobs (jobs.diagnosis_id); the orchestrator that drives it holds a lease like a worker's,
-- so a diagnosis left 'running' by a stopped or crashed server is taken up again.
CREATE TABLE diagnoses (
    id               INTEGER PRIMARY KEY,
    study_id         INTEGER NOT NULL REFERENCES studies (id) ON DELETE CASCADE,
    measured_id      INTEGER NOT NULL REFERENCES measured_datasets (id),
    options_json     TEXT NOT NULL,             -- the request's options, as validated
    idempotency_key  TEXT UNIQUE,
    status           TEXT NOT NULL DEFAULT 'queued'
                     CHECK (status IN ('queued', 'running', 'done', 'failed', 'cancelled')),
    stage            TEXT,                      -- DiagnosisProgress: baseline, fit, refine, held_out, done
    message          TEXT,
    runs_done        INTEGER NOT NULL DEFAULT 0,
    runs_planned     INTEGER NOT NULL DEFAULT 0,
    fraction         REAL NOT NULL DEFAULT 0,
    owner            TEXT,                      -- orchestrator holding the lease, NULL when none
    lease_expires_at REAL,
    resumes          INTEGER NOT NULL DEFAULT 0,   -- times taken up again after a stop or crash
    error            TEXT,
    verdict          TEXT,
    report_json      TEXT,                      -- silo::to_json(DiagnosisReport)
    report_text      TEXT,                      -- silo::to_text(DiagnosisReport)
    created_at       REAL NOT NULL,
    started_at       REAL,
    updated_at       REAL NOT NULL,
    finished_at      REAL
);
CREATE INDEX diagnoses_by_study ON diagnoses (study_id, id);
CREATE INDEX diagnoses_open ON diagnoses (status, id);

-- Diagnosis runs are jobs of the study with diagnosis_id set (and case_index = -id, clear of the
-- study's own 0..n-1); run_key (SHA-256 of the diagnosis id and the case JSON) makes a
-- re-submitted run find its job instead of queueing it twice. Study views leave them out.
ALTER TABLE jobs ADD COLUMN diagnosis_id INTEGER REFERENCES diagnoses (id) ON DELETE CASCADE;
ALTER TABLE jobs ADD COLUMN run_key TEXT;
CREATE UNIQUE INDEX jobs_by_run_key ON jobs (run_key);
CREATE INDEX jobs_by_diagnosis ON jobs (diagnosis_id, state);
