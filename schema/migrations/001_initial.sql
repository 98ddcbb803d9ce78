-- Granary queue and results, schema version 1.
-- Applied once at start-up by server/store/store.cpp (embedded into the binaries at build time).
-- Times are Unix seconds (REAL, UTC). Leases compare only against the clock of the process
-- that owns the database (the server, or every local worker on one machine).

-- Facts about this database file. instance_id names checkpoint files, so a new database never
-- resumes a checkpoint left behind by an older one whose job ids collide.
CREATE TABLE meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
) WITHOUT ROWID;
INSERT INTO meta (key, value) VALUES ('instance_id', lower(hex(randomblob(8))));

CREATE TABLE studies (
    id              INTEGER PRIMARY KEY,
    name            TEXT NOT NULL,
    source_name     TEXT NOT NULL DEFAULT '',   -- file name given at submission, '' if none
    source_text     TEXT NOT NULL,              -- the study file exactly as submitted
    source_sha256   TEXT NOT NULL,
    idempotency_key TEXT UNIQUE,                -- a repeated submission with this key is a no-op
    submitted_at    REAL NOT NULL
);

-- One job per case and replicate of a study.
CREATE TABLE jobs (
    id                 INTEGER PRIMARY KEY,
    study_id           INTEGER NOT NULL REFERENCES studies (id) ON DELETE CASCADE,
    case_index         INTEGER NOT NULL,        -- position in the expanded study
    case_name          TEXT NOT NULL,
    replicate          INTEGER NOT NULL,
    diameter_ratio     REAL NOT NULL,
    fines_fraction     REAL NOT NULL,
    seed               INTEGER NOT NULL,
    threads            INTEGER NOT NULL,
    case_json          TEXT NOT NULL,           -- the whole input of the run (case_to_json)
    state              TEXT NOT NULL DEFAULT 'queued'
                       CHECK (state IN ('queued', 'running', 'done', 'failed', 'cancelled')),
    failures           INTEGER NOT NULL DEFAULT 0,  -- failed or lost attempts since the last retry
    max_failures       INTEGER NOT NULL CHECK (max_failures >= 1),
    not_before         REAL NOT NULL DEFAULT 0, -- retry back-off: not claimable before this
    lease_token        TEXT UNIQUE,             -- secret of the attempt holding the lease
    lease_expires_at   REAL,
    current_attempt_id INTEGER REFERENCES attempts (id),
    last_error         TEXT,
    error_kind         TEXT CHECK (error_kind IN ('deterministic', 'transient', 'lease_expired', 'cancelled')),
    created_at         REAL NOT NULL,
    updated_at         REAL NOT NULL,
    finished_at        REAL,
    UNIQUE (study_id, case_index),
    -- A job holds a lease exactly while it runs.
    CHECK ((state = 'running') = (lease_token IS NOT NULL AND lease_expires_at IS NOT NULL))
);
CREATE INDEX jobs_claimable ON jobs (state, not_before, id);
CREATE INDEX jobs_by_study ON jobs (study_id, state);
CREATE INDEX jobs_by_lease ON jobs (state, lease_expires_at);

-- Every claim of a job, with the provenance of the process that ran it.
CREATE TABLE attempts (
    id                      INTEGER PRIMARY KEY,
    job_id                  INTEGER NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    number                  INTEGER NOT NULL,   -- 1, 2, ... per job
    lease_token             TEXT NOT NULL UNIQUE,
    state                   TEXT NOT NULL DEFAULT 'running'
                            CHECK (state IN ('running', 'succeeded', 'failed', 'interrupted',
                                             'lease_expired', 'cancelled')),
    worker_id               TEXT NOT NULL,
    host                    TEXT NOT NULL,
    engine_version          TEXT NOT NULL,      -- git hash the worker was built from
    resumed_from_checkpoint INTEGER NOT NULL DEFAULT 0,
    started_at              REAL NOT NULL,
    heartbeat_at            REAL NOT NULL,
    ended_at                REAL,
    error                   TEXT,
    UNIQUE (job_id, number)
);

-- Latest progress report of a job's running attempt.
CREATE TABLE progress (
    job_id           INTEGER PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    attempt_id       INTEGER NOT NULL REFERENCES attempts (id) ON DELETE CASCADE,
    phase            TEXT NOT NULL,
    fraction_done    REAL NOT NULL,
    simulated_time_s REAL NOT NULL,
    particles_inside INTEGER NOT NULL,
    eta_s            REAL,                      -- NULL: unknown
    updated_at       REAL NOT NULL
);

-- What a finished run measured. The scalar columns are the queryable projection (NULL where
-- the engine reported a non-finite number); result_json is the engine's lossless record
-- (result_to_json) with its time series moved to time_samples.
CREATE TABLE results (
    job_id               INTEGER PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    attempt_id           INTEGER NOT NULL UNIQUE REFERENCES attempts (id),
    flow_rate_kg_s       REAL,
    flow_valid           INTEGER NOT NULL,
    flow_r_squared       REAL,
    beverloo_kg_s        REAL,         -- prediction from the measured bulk density
    arteaga_tuzun_limit  REAL,         -- prediction 4 / (4 + DR); 0 for one species
    jammed               INTEGER NOT NULL,
    mass_left_kg         REAL,
    porosity             REAL,
    bulk_density_kg_m3   REAL,
    particle_count       INTEGER NOT NULL,
    fill_time_s          REAL,
    settle_time_s        REAL,
    discharge_time_s     REAL,
    steps                INTEGER NOT NULL,
    wall_seconds         REAL,
    result_json          TEXT NOT NULL,
    created_at           REAL NOT NULL
);

-- The segregation curve: phi_F / phi_F0 against M / M0, one row per trolley sample.
CREATE TABLE segregation_samples (
    job_id                INTEGER NOT NULL REFERENCES results (job_id) ON DELETE CASCADE,
    idx                   INTEGER NOT NULL,
    mass_kg               REAL,
    fines_fraction        REAL,
    fines_ratio           REAL,
    cumulative_mass_ratio REAL,
    PRIMARY KEY (job_id, idx)
) WITHOUT ROWID;

-- Mass against time after the outlet opens; per-species values as JSON arrays in the order
-- of the result's fill (coarse first).
CREATE TABLE time_samples (
    job_id           INTEGER NOT NULL REFERENCES results (job_id) ON DELETE CASCADE,
    idx              INTEGER NOT NULL,
    time_s           REAL,
    discharged_kg    TEXT NOT NULL,
    inside_kg        TEXT NOT NULL,
    particles_inside INTEGER NOT NULL,
    PRIMARY KEY (job_id, idx)
) WITHOUT ROWID;

-- Lab measurements uploaded for a study (POST /api/studies/{id}/measured, not served yet).
CREATE TABLE measured_datasets (
    id          INTEGER PRIMARY KEY,
    study_id    INTEGER NOT NULL REFERENCES studies (id) ON DELETE CASCADE,
    source_name TEXT NOT NULL DEFAULT '',
    data_json   TEXT NOT NULL,                  -- analysis::to_json(MeasuredDataset)
    uploaded_at REAL NOT NULL
);
CREATE INDEX measured_by_study ON measured_datasets (study_id);

-- Provenance of each job: the study file and the attempt that produced its result
-- (or, while unfinished, its latest attempt).
CREATE VIEW job_provenance AS
SELECT j.id             AS job_id,
       s.source_name    AS study_file,
       s.source_sha256  AS study_sha256,
       a.engine_version AS engine_version,
       j.seed           AS seed,
       j.threads        AS threads,
       a.host           AS host,
       a.worker_id      AS worker_id,
       a.id             AS attempt_id,
       a.started_at     AS started_at,
       a.ended_at       AS ended_at
FROM jobs j
JOIN studies s ON s.id = j.study_id
LEFT JOIN attempts a
       ON a.id = COALESCE((SELECT r.attempt_id FROM results r WHERE r.job_id = j.id), j.current_attempt_id);
