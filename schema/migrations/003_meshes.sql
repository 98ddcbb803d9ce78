-- Granary schema version 3: wall meshes by content (server/catalog/mesh_catalog.cpp).
-- A study names a mesh by the SHA-256 of its STL bytes; workers fetch the bytes by that hash and
-- check it before running, so no job ever names a file of the host it runs on. Rows are never
-- changed or deleted: a hash always means the same bytes.
CREATE TABLE meshes (
    sha256      TEXT PRIMARY KEY CHECK (length(sha256) = 64),
    content     BLOB NOT NULL,                 -- the STL file exactly as uploaded
    size_bytes  INTEGER NOT NULL,
    triangles   INTEGER NOT NULL CHECK (triangles > 0),
    uploaded_at REAL NOT NULL
);
