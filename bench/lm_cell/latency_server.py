#!/usr/bin/env python3
"""An OpenAI-compatible completions server that costs a fixed latency per
request, as a remote model does, and answers at once otherwise: each
request is served on its own thread (what vLLM or a hosted API does with
concurrent requests). The answer is a deterministic function of the prompt.

  python3 bench/lm_cell/latency_server.py --port 0 --latency-ms 200
prints "port N" once listening; POST /v1/completions and /v1/chat/completions.
"""
import argparse
import hashlib
import json
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

ROOMS = ["kitchen", "bedroom", "bathroom", "living room", "hallway", "office", "laundry room", "dining room"]


def answer(prompt):
    h = int(hashlib.sha256(prompt.encode()).hexdigest(), 16)
    room = ROOMS[h % len(ROOMS)]
    if prompt.rstrip().endswith("usually in"):
        return " the " + room + "."
    return " walk into the " + room + " and turn left.\n"


class Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"
    latency = 0.2
    served = 0
    lock = threading.Lock()

    def do_POST(self):
        body = json.loads(self.rfile.read(int(self.headers.get("Content-Length", 0))) or b"{}")
        time.sleep(self.latency)
        if self.path.endswith("/chat/completions"):
            text = answer(body["messages"][-1]["content"])
            choice = {"index": 0, "message": {"role": "assistant", "content": text}, "finish_reason": "stop"}
        else:
            text = answer(body.get("prompt", ""))
            choice = {"index": 0, "text": text, "finish_reason": "stop"}
        data = json.dumps({"id": "bench", "object": "text_completion", "choices": [choice]}).encode()
        with Handler.lock:
            Handler.served += 1
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        self.wfile.write(data)

    def log_message(self, *args):
        pass


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--port", type=int, default=0)
    ap.add_argument("--latency-ms", type=float, default=200.0)
    args = ap.parse_args()
    Handler.latency = args.latency_ms / 1000.0
    # A real server's backlog: the default listen(5) drops simultaneous
    # connects beyond 5, which then wait out TCP's 1 s SYN retry.
    ThreadingHTTPServer.request_queue_size = 128
    server = ThreadingHTTPServer(("127.0.0.1", args.port), Handler)
    server.daemon_threads = True
    print("port %d" % server.server_address[1], flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    sys.stderr.write("served %d requests\n" % Handler.served)


if __name__ == "__main__":
    main()
