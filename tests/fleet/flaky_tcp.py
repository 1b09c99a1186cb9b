"""A TCP relay on loopback that can go dead one way or both and cut every connection: a field radio link at its
worst, for the WebSocket tests (the mirror's and the fleet transport's)."""

import asyncio


class FlakyLink:
    """TCP between robots and a server that can go dead one way or both (what it carries is lost from then on)
    and cut every connection: a field radio link at its worst, on loopback."""

    def __init__(self, target_port: int) -> None:
        self.target_port = target_port
        self.dead: set[str] = set()  # "up" (robot → server), "down" (server → robot)
        self.connections = 0
        self._writers: list = []

    async def start(self) -> int:
        self._server = await asyncio.start_server(self._connection, "127.0.0.1", 0)
        return self._server.sockets[0].getsockname()[1]

    async def _connection(self, reader, writer) -> None:
        self.connections += 1
        up_reader, up_writer = await asyncio.open_connection("127.0.0.1", self.target_port)
        self._writers += [writer, up_writer]
        await asyncio.gather(self._pipe(reader, up_writer, "up"), self._pipe(up_reader, writer, "down"),
                             return_exceptions=True)

    async def _pipe(self, reader, writer, way: str) -> None:
        try:
            while data := await reader.read(1 << 16):
                if way not in self.dead:
                    writer.write(data)
        finally:
            writer.close()

    def cut(self) -> None:
        for writer in self._writers:
            writer.transport.abort()
        self._writers.clear()
        self.dead.clear()

    async def close(self) -> None:
        self.cut()
        self._server.close()
        await self._server.wait_closed()
