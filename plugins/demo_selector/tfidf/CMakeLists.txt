mic_plugin(tfidf.cpp LIBS mic_plugin_support)
