"""A tiny MJPEG-over-HTTP camera on 127.0.0.1 for tests; it can be stopped and restarted on the same port."""

from __future__ import annotations

import socket
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import cv2
import numpy as np

BOUNDARY = "frame"
FRAME_PERIOD_S = 0.04


def test_image(width: int = 640, height: int = 480) -> np.ndarray:
    img = np.zeros((height, width, 3), np.uint8)
    img[:, : width // 2] = (0, 0, 255)     # left half red (BGR)
    img[:, width // 2:] = (0, 255, 0)      # right half green
    return img


class MjpegServer:
    def __init__(self, port: int = 0, image: np.ndarray | None = None) -> None:
        ok, jpg = cv2.imencode(".jpg", test_image() if image is None else image)
        assert ok
        self.jpeg = jpg.tobytes()
        self.stop_event = threading.Event()
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def do_GET(self):
                self.send_response(200)
                self.send_header("Content-Type", f"multipart/x-mixed-replace; boundary={BOUNDARY}")
                self.end_headers()
                try:
                    while not server.stop_event.is_set():
                        self.wfile.write(f"--{BOUNDARY}\r\nContent-Type: image/jpeg\r\n"
                                         f"Content-Length: {len(server.jpeg)}\r\n\r\n".encode() + server.jpeg + b"\r\n")
                        time.sleep(FRAME_PERIOD_S)
                except (BrokenPipeError, ConnectionResetError):
                    pass

        ThreadingHTTPServer.allow_reuse_address = True
        self.httpd = ThreadingHTTPServer(("127.0.0.1", port), Handler)
        self.httpd.daemon_threads = True
        self.port = self.httpd.server_address[1]
        self.url = f"http://127.0.0.1:{self.port}/stream.mjpg"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def stop(self) -> None:
        self.stop_event.set()
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join(2.0)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
