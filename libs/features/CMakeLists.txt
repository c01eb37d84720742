# DUET's feature stores (HDF5, read with Debian's libhdf5; found at the top
# level): per-view image features and per-object features, looked up lazily
# with a bounded cache.
mic_library(features DEPS mic_base PkgConfig::HDF5)
