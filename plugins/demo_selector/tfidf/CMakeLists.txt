mic_plugin(tfidf.cpp LIBS mic::reverie mic::text)
