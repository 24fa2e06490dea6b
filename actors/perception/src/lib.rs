//! S0 perception (RANSAC table, organized connected components, edges, centroid): not built yet.
