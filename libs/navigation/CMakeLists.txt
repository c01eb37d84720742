# What a policy remembers of the navigation graph in one episode.
mic_library(navigation DEPS mic_interfaces mic_base)
