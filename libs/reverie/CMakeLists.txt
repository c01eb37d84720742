# The REVERIE / MiC release data: room and object vocabularies, demonstration
# pools, word vectors, view features, the goal and step cues policies read,
# and the ranking rule of ROASP and the selectors.
mic_library(reverie DEPS mic_interfaces mic_base mic_text mic_formats Eigen3::Eigen)
