# rtlplan: the dashboard server with the browser app embedded.
#   docker build -t rtlplan . && docker run -p 8080:8080 rtlplan
# Bound to 0.0.0.0 with no RTLPLAN_TOKEN, the server generates a token and prints the dashboard
# URL carrying it (`docker logs`): open http://127.0.0.1:8080/?token=... . Every API request and socket needs it.
# Every stage runs scripts/build.sh, the same build script used outside Docker.

# --- 1. front end (web/ → web/dist) ---------------------------------------------------------
FROM node:20-bookworm-slim AS web
WORKDIR /src
COPY web/package.json web/package-lock.json web/
COPY scripts/build.sh scripts/build.sh
COPY web web
RUN bash scripts/build.sh web

# --- 2. the rtlplan binary (embeds web/dist) ------------------------------------------------
FROM rust:1.95-bookworm AS server
WORKDIR /src
COPY . .
COPY --from=web /src/web/dist web/dist
RUN bash scripts/build.sh server

# --- 3. slim runtime, non-root --------------------------------------------------------------
FROM debian:bookworm-slim
RUN useradd --system --uid 10001 --create-home --home-dir /home/rtlplan rtlplan
COPY --from=server /src/target/release/rtlplan /usr/local/bin/rtlplan
# The shipped scenarios and motions are embedded in the binary: no specs/ to copy.
USER 10001
WORKDIR /home/rtlplan
EXPOSE 8080
ENTRYPOINT ["/usr/local/bin/rtlplan", "serve", "--bind", "0.0.0.0:8080", "--data-dir", "/home/rtlplan/data"]
CMD ["--scenario", "whiteboard"]
